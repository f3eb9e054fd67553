fn main() {
    for name in ["note-a", "note-b", "note-c"] {
        let p = scaena::presets::find(name).expect("preset");
        let scene = scaena::presets::load(p).expect("load");
        let r = scaena::illuminance::render(&scene, scaena::illuminance::Method::Fast, &|_| {});
        let a = scaena::analysis::analyse(&scene, &r);
        let res = scaena::report::results::results(&scene, a);
        let v = serde_json::to_value(&res).expect("json");
        let s = &v["surfaces"][0];
        println!("== {name}");
        println!("verdict {}", v["verdict"]);
        println!("shadows {}", s["shadows"]);
        for src in s["sources"].as_array().expect("a") {
            println!(
                "  {} regions={} shadow={} umbra={} pen={} width={}",
                src["label"],
                src["shadow_regions"].as_array().map_or(0, |x| x.len()),
                src["shadow_area_m2"],
                src["umbra_area_m2"],
                src["penumbra_area_m2"],
                src["penumbra_width"]
            );
        }
        println!("contrast {}", s["contrast"]);
        println!("note {}", s["note_v0_1"]);
        println!(
            "mixing {} {}",
            s["colour_mixing"]["detected"], s["colour_mixing"]["zones"]
        );
        for g in s["geometry"].as_array().expect("g") {
            println!("  geo: {}", g["explanation"]);
        }
        println!("illum {}", s["illuminance"]);
    }
}
