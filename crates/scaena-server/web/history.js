// Undo and redo for the Lab: snapshots of the one scene state (the scene
// file's JSON, a few kilobytes), as editors with a trusted undo keep them.
//
// Every edit is committed as one step: a drag when the pointer is released
// (its intermediate states are never recorded), typing and sliders after a
// short pause, a load (preset, file, link, reset) at once. Undo and redo
// move along the steps; a new edit after an undo drops the steps ahead.
// The steps live in sessionStorage too, so that Back, Forward and reload
// bring the work back with its undo history.

const STORE = "scaena-lab-history";
const QUIET_MS = 450;

export class History {
  /** `max`: steps kept (the oldest are dropped beyond it). */
  constructor(max = 200) {
    this.max = max;
    this.steps = []; // { json, label }
    this.at = -1;
    this.savedJson = null; // the scene as last loaded or exported: not "edited"
    this.timer = null;
    this.paused = false; // during a drag
    this.onChange = () => {};
  }

  get current() { return this.at >= 0 ? this.steps[this.at].json : null; }
  canUndo() { return this.at > 0; }
  canRedo() { return this.at < this.steps.length - 1; }
  undoLabel() { return this.canUndo() ? this.steps[this.at].label : ""; }
  redoLabel() { return this.canRedo() ? this.steps[this.at + 1].label : ""; }

  /** Record `scene` as a step now (nothing when it equals the current step). */
  commit(scene, label = "edit") {
    clearTimeout(this.timer);
    this.timer = null;
    const json = JSON.stringify(scene);
    if (json === this.current) return false;
    this.steps.splice(this.at + 1);
    this.steps.push({ json, label });
    if (this.steps.length > this.max) this.steps.splice(0, this.steps.length - this.max);
    this.at = this.steps.length - 1;
    this.save();
    this.onChange();
    return true;
  }

  /** The scene changed by typing or a slider: commit after a quiet moment (never during a drag). */
  touch(scene, label = "edit") {
    if (this.paused) return;
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.commit(scene, label), QUIET_MS);
    this.onChange();
  }

  /** Commit what is pending now (before an undo, a load or an export). */
  flush(scene) {
    if (this.timer) this.commit(scene);
  }

  /** The scene of the step before, or null. */
  undo(scene) {
    this.flush(scene);
    if (!this.canUndo()) return null;
    this.at--;
    this.save();
    this.onChange();
    return JSON.parse(this.current);
  }

  redo(scene) {
    this.flush(scene);
    if (!this.canRedo()) return null;
    this.at++;
    this.save();
    this.onChange();
    return JSON.parse(this.current);
  }

  /** The scene as it is now counts as saved (loaded, exported, linked). */
  markSaved(scene) {
    this.savedJson = JSON.stringify(scene);
    this.save();
    this.onChange();
  }

  /** The scene has edits that are in no file or link the user has taken. */
  edited(scene) {
    return this.savedJson !== null && JSON.stringify(scene) !== this.savedJson;
  }

  save() {
    try {
      sessionStorage.setItem(STORE, JSON.stringify({ steps: this.steps, at: this.at, savedJson: this.savedJson }));
    } catch {
      // full (large inline IES profiles): keep the newest half
      if (this.steps.length > 4) {
        const drop = Math.floor(this.steps.length / 2);
        this.steps.splice(0, drop);
        this.at = Math.max(0, this.at - drop);
        this.save();
      }
    }
  }

  /** Take back the stored steps when their current scene is `scene` (reload, Back, Forward). */
  restore(scene) {
    try {
      const s = JSON.parse(sessionStorage.getItem(STORE) || "null");
      if (!s || !Array.isArray(s.steps) || !s.steps[s.at]) return false;
      if (s.steps[s.at].json !== JSON.stringify(scene)) return false;
      this.steps = s.steps;
      this.at = s.at;
      this.savedJson = s.savedJson;
      this.onChange();
      return true;
    } catch {
      return false;
    }
  }
}

/**
 * Ask before replacing edited work (an in-page dialog: nothing blocks the
 * page). Resolves true when the user goes ahead.
 */
export function askDiscard(question) {
  const d = document.getElementById("confirm");
  if (!d || typeof d.showModal !== "function") return Promise.resolve(true);
  document.getElementById("confirm-text").textContent = question;
  return new Promise((resolve) => {
    const done = (ok) => {
      d.removeEventListener("close", onClose);
      resolve(ok);
    };
    const onClose = () => done(d.returnValue === "ok");
    d.addEventListener("close", onClose);
    d.returnValue = "";
    d.showModal();
    document.getElementById("confirm-ok").focus();
  });
}
