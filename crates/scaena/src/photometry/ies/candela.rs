//! Evaluating a parsed IES table: the candela value `I(γ, C)` by bilinear
//! interpolation in degrees over the vertical angles γ and the horizontal
//! angles C (after unfolding the file's [`HorizontalSymmetry`] onto the full
//! circle), the total flux of that same interpolant, and the angles at which
//! it falls to a fraction of its peak.

use std::f64::consts::PI;

use super::{HorizontalSymmetry, IesProfile};

/// Bracketing indices and weight for `x` in the increasing `grid`:
/// `value = (1 − t)·v[i0] + t·v[i1]`. Clamps to the ends.
fn bracket(grid: &[f64], x: f64) -> (usize, usize, f64) {
    let n = grid.len();
    let k = grid.partition_point(|&g| g <= x);
    if k == 0 {
        return (0, 0, 0.0);
    }
    if k >= n {
        let last = n.saturating_sub(1);
        return (last, last, 0.0);
    }
    let (i0, i1) = (k - 1, k);
    let (g0, g1) = match (grid.get(i0), grid.get(i1)) {
        (Some(&a), Some(&b)) => (a, b),
        _ => return (i0, i0, 0.0),
    };
    let t = if g1 > g0 {
        ((x - g0) / (g1 - g0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (i0, i1, t)
}

/// `∫_a^b I(γ) sin γ dγ` (γ in radians) for `I` linear from `ia` at `a` to
/// `ib` at `b`:
/// `= ia cos a − ib cos b + (ib − ia)(sin b − sin a)/(b − a)`,
/// evaluated with sum-to-product identities to limit cancellation.
fn linear_segment_sin_integral(a: f64, b: f64, ia: f64, ib: f64) -> f64 {
    let h = b - a;
    if h <= 0.0 {
        return 0.0;
    }
    let mid = 0.5 * (a + b);
    let s = (0.5 * h).sin();
    let cos_a_minus_cos_b = 2.0 * mid.sin() * s;
    let sin_b_minus_sin_a = 2.0 * mid.cos() * s;
    // ia cos a − ib cos b = ib (cos a − cos b) − (ib − ia) cos a
    ib * cos_a_minus_cos_b + (ib - ia) * (sin_b_minus_sin_a / h - a.cos())
}

impl IesProfile {
    /// Maps an azimuth in degrees (`[0, 360)`) to `(i0, i1, t)` in the
    /// horizontal-angle table according to the symmetry.
    fn horizontal_lookup(&self, c_deg: f64) -> Option<(usize, usize, f64)> {
        let h = &self.horizontal_deg;
        let symmetry = self.symmetry()?;
        let c = match symmetry {
            HorizontalSymmetry::Rotational => return Some((0, 0, 0.0)),
            HorizontalSymmetry::Quadrant => {
                if c_deg <= 90.0 {
                    c_deg
                } else if c_deg <= 180.0 {
                    180.0 - c_deg
                } else if c_deg <= 270.0 {
                    c_deg - 180.0
                } else {
                    360.0 - c_deg
                }
            }
            HorizontalSymmetry::Bilateral => {
                if c_deg > 180.0 {
                    360.0 - c_deg
                } else {
                    c_deg
                }
            }
            HorizontalSymmetry::Bilateral90To270 => {
                if c_deg < 90.0 {
                    180.0 - c_deg
                } else if c_deg > 270.0 {
                    540.0 - c_deg
                } else {
                    c_deg
                }
            }
            HorizontalSymmetry::Full => {
                let last = *h.last()?;
                if c_deg > last {
                    let gap = 360.0 - last;
                    let t = if gap > 0.0 {
                        ((c_deg - last) / gap).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    return Some((h.len() - 1, 0, t));
                }
                c_deg
            }
        };
        Some(bracket(h, c))
    }

    /// Intensity of horizontal row `row` at vertical angle `gamma_deg`,
    /// linear in γ between vertical angles, 0 outside the vertical range.
    fn row_intensity(&self, row: usize, gamma_deg: f64) -> f64 {
        let Some(values) = self.candela.get(row) else {
            return 0.0;
        };
        let n = values.len().min(self.vertical_deg.len());
        let grid = self.vertical_deg.get(..n).unwrap_or(&[]);
        let (Some(&first), Some(&last)) = (grid.first(), grid.last()) else {
            return 0.0;
        };
        // A tiny tolerance absorbs degree/radian round-off at the ends.
        if gamma_deg < first - 1e-9 || gamma_deg > last + 1e-9 {
            return 0.0;
        }
        let (i0, i1, t) = bracket(grid, gamma_deg);
        let a = values.get(i0).copied().unwrap_or(0.0);
        let b = values.get(i1).copied().unwrap_or(0.0);
        a + (b - a) * t
    }

    /// Luminous intensity in candela in the direction (`gamma_rad`, `c_rad`):
    ///
    /// * `gamma_rad` — angle from the photometric axis in radians (0 = along
    ///   the axis, the type-C "nadir"); values outside `[0, π]` are folded
    ///   (a negative γ at azimuth C is the direction `|γ|` at `C + π`).
    /// * `c_rad` — azimuth around the axis in radians, from the C0
    ///   half-plane, any value (taken modulo 2π).
    ///
    /// Bilinear interpolation in (γ, C) measured in degrees, after mapping C
    /// into the file's range using its [`HorizontalSymmetry`]. Directions with
    /// γ below the first or beyond the last vertical angle have intensity 0.
    /// Returns 0 for non-finite input.
    pub fn intensity_cd(&self, gamma_rad: f64, c_rad: f64) -> f64 {
        let (gamma_deg, c_deg) = (gamma_rad.to_degrees(), c_rad.to_degrees());
        if !gamma_deg.is_finite() || !c_deg.is_finite() {
            return 0.0;
        }
        let mut gamma = gamma_deg.rem_euclid(360.0);
        let mut c = c_deg;
        if gamma > 180.0 {
            gamma = 360.0 - gamma;
            c += 180.0;
        }
        let mut c = c.rem_euclid(360.0);
        if c >= 360.0 {
            c = 0.0;
        }
        let Some((i0, i1, t)) = self.horizontal_lookup(c) else {
            return 0.0;
        };
        let a = self.row_intensity(i0, gamma);
        let b = self.row_intensity(i1, gamma);
        a + (b - a) * t
    }

    /// Largest tabulated intensity in candela (0 for an empty table).
    pub fn peak_cd(&self) -> f64 {
        self.candela
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
    }

    /// `∫ I(γ) sin γ dγ` over the vertical range for one horizontal row
    /// (exact for the piecewise-linear interpolant), in cd·sr per radian of C.
    fn row_integral(&self, row: usize) -> f64 {
        let Some(values) = self.candela.get(row) else {
            return 0.0;
        };
        let points: Vec<(f64, f64)> = self
            .vertical_deg
            .iter()
            .zip(values)
            .map(|(&g, &v)| (g.to_radians(), v))
            .collect();
        points
            .windows(2)
            .map(|w| match w {
                [(a, ia), (b, ib)] => linear_segment_sin_integral(*a, *b, *ia, *ib),
                _ => 0.0,
            })
            .sum()
    }

    /// Total luminous flux in lumens,
    ///
    /// `Φ = ∫∫ I(γ, C) sin γ dγ dC` over the whole sphere,
    ///
    /// integrating the same bilinear interpolant that
    /// [`intensity_cd`](Self::intensity_cd) evaluates: exactly per vertical
    /// segment (`I` linear in γ times `sin γ` has a closed form), then by the
    /// trapezoid rule in C (exact, since `I` is linear in C between planes),
    /// and multiplied out over the full circle by the symmetry.
    pub fn flux_lm(&self) -> f64 {
        let Some(symmetry) = self.symmetry() else {
            return self.flux_lm_brute_force();
        };
        let rows: Vec<f64> = (0..self.horizontal_deg.len())
            .map(|i| self.row_integral(i))
            .collect();
        let trapezoid = |from: usize, to: usize, span_rad: f64| {
            let a = rows.get(from).copied().unwrap_or(0.0);
            let b = rows.get(to).copied().unwrap_or(0.0);
            0.5 * span_rad * (a + b)
        };
        let over_table: f64 = self
            .horizontal_deg
            .windows(2)
            .enumerate()
            .map(|(i, w)| match w {
                [c0, c1] => trapezoid(i, i + 1, (c1 - c0).to_radians()),
                _ => 0.0,
            })
            .sum();
        match symmetry {
            HorizontalSymmetry::Rotational => 2.0 * PI * rows.first().copied().unwrap_or(0.0),
            HorizontalSymmetry::Quadrant => 4.0 * over_table,
            HorizontalSymmetry::Bilateral | HorizontalSymmetry::Bilateral90To270 => {
                2.0 * over_table
            }
            HorizontalSymmetry::Full => {
                let last = self.horizontal_deg.last().copied().unwrap_or(360.0);
                let n = self.horizontal_deg.len();
                over_table + trapezoid(n - 1, 0, (360.0 - last).max(0.0).to_radians())
            }
        }
    }

    /// Fallback for tables whose horizontal angles match no symmetry (only
    /// possible if the public fields were edited): midpoint rule on a
    /// 0.25° × 1° grid over the sphere.
    fn flux_lm_brute_force(&self) -> f64 {
        let (n_gamma, n_c) = (720, 360);
        let (d_gamma, d_c) = (PI / f64::from(n_gamma), 2.0 * PI / f64::from(n_c));
        let mut total = 0.0;
        for i in 0..n_gamma {
            let gamma = (f64::from(i) + 0.5) * d_gamma;
            let ring: f64 = (0..n_c)
                .map(|j| self.intensity_cd(gamma, (f64::from(j) + 0.5) * d_c))
                .sum();
            total += ring * gamma.sin() * d_gamma * d_c;
        }
        total
    }

    /// The vertical angle γ in degrees, in the half-plane at azimuth
    /// `c_rad`, at which the intensity first falls to `fraction` of that
    /// half-plane's maximum, searching outward from the angle of the
    /// maximum. Linear in γ between table angles, as
    /// [`intensity_cd`](Self::intensity_cd). `None` if `fraction` is not in
    /// `(0, 1)`, the half-plane is dark, or it never falls that far within
    /// the table (the end of the table counts as a fall to 0 only if the
    /// last angle is below 180°).
    pub fn angle_at_fraction_deg(&self, c_rad: f64, fraction: f64) -> Option<f64> {
        if fraction.is_nan() || fraction <= 0.0 || fraction >= 1.0 {
            return None;
        }
        let samples: Vec<(f64, f64)> = self
            .vertical_deg
            .iter()
            .map(|&g| (g, self.intensity_cd(g.to_radians(), c_rad)))
            .collect();
        let (peak_index, peak) =
            samples.iter().enumerate().fold(
                (0, 0.0),
                |best, (i, &(_, v))| if v > best.1 { (i, v) } else { best },
            );
        if peak <= 0.0 {
            return None;
        }
        let threshold = fraction * peak;
        let after_peak = samples.get(peak_index..)?;
        let crossing = after_peak.windows(2).find_map(|pair| match pair {
            [(g0, v0), (g1, v1)] if *v1 <= threshold => {
                let t = if v0 > v1 {
                    (v0 - threshold) / (v0 - v1)
                } else {
                    0.0
                };
                Some(g0 + t.clamp(0.0, 1.0) * (g1 - g0))
            }
            _ => None,
        });
        if crossing.is_some() {
            return crossing;
        }
        // Past the last vertical angle the intensity is 0.
        let &(last_gamma, _) = samples.last()?;
        (last_gamma < 180.0).then_some(last_gamma)
    }

    /// Full angle in degrees in the C0–C180 plane at which the intensity
    /// is `fraction` of the peak: `γ(C0) + γ(C180)` from
    /// [`angle_at_fraction_deg`](Self::angle_at_fraction_deg). For a
    /// distribution peaking on the axis, `fraction = 0.5` gives the beam
    /// angle and `0.1` the field angle as GDTF and IES define them.
    pub fn full_angle_at_fraction_deg(&self, fraction: f64) -> Option<f64> {
        let a = self.angle_at_fraction_deg(0.0, fraction)?;
        let b = self.angle_at_fraction_deg(PI, fraction)?;
        Some(a + b)
    }
}
