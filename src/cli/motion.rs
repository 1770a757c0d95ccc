//! `run --move NAME=PATH`: an emitter moved along a path while it runs,
//! the way an app moves one with `Simulation::set_emitter_transform`.

use glam::{Mat4, Vec3};

/// A path an emitter follows from where the file puts it.
#[derive(Debug, Clone, PartialEq)]
pub enum Path {
    /// `VX,VY,VZ`: a straight line at this velocity (units a second).
    Line(Vec3),
    /// `circle:RADIUS,PERIOD`: a horizontal circle (about +y) of this
    /// radius, once round every PERIOD seconds, starting at +x.
    Circle { radius: f32, period: f32 },
}

impl Path {
    /// World from emitter at `t` seconds: the file's place moved along the
    /// path (a circle is centred where the file puts the emitter, minus
    /// its radius along x, so that it starts there).
    pub fn at(&self, t: f32) -> Mat4 {
        match *self {
            Path::Line(v) => Mat4::from_translation(v * t),
            Path::Circle { radius, period } => {
                let a = std::f32::consts::TAU * t / period;
                Mat4::from_translation(Vec3::new(radius * (a.cos() - 1.0), 0.0, radius * a.sin()))
            }
        }
    }
}

/// `NAME=VX,VY,VZ` or `NAME=circle:RADIUS,PERIOD`.
pub fn parse(s: &str) -> Result<(String, Path), String> {
    let (name, path) = s.split_once('=').ok_or_else(|| {
        format!("--move {s}: expected NAME=VX,VY,VZ or NAME=circle:RADIUS,PERIOD")
    })?;
    let numbers = |text: &str| -> Result<Vec<f32>, String> {
        text.split(',')
            .map(|x| {
                let v: f32 = x
                    .trim()
                    .parse()
                    .map_err(|_| format!("--move {s}: `{x}` is not a number"))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(format!("--move {s}: `{x}` is not a finite number"))
                }
            })
            .collect()
    };
    let path = match path.strip_prefix("circle:") {
        Some(rest) => match numbers(rest)?[..] {
            [radius, period] if radius > 0.0 && period > 0.0 => Path::Circle { radius, period },
            _ => {
                return Err(format!(
                    "--move {s}: a circle is circle:RADIUS,PERIOD, both more than 0"
                ));
            }
        },
        None => match numbers(path)?[..] {
            [x, y, z] => Path::Line(Vec3::new(x, y, z)),
            _ => return Err(format!("--move {s}: a velocity is three numbers, VX,VY,VZ")),
        },
    };
    Ok((name.to_string(), path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_circles_parse_and_place() {
        let (name, p) = parse("torch=2,0,-1").unwrap();
        assert_eq!(name, "torch");
        assert_eq!(
            p.at(0.5).transform_point3(Vec3::ZERO),
            Vec3::new(1.0, 0.0, -0.5)
        );
        let (_, c) = parse("torch=circle:2,4").unwrap();
        assert!(c.at(0.0).transform_point3(Vec3::ZERO).length() < 1e-6);
        // A quarter turn: from +x round to +z about the centre (-2, 0, 0).
        let q = c.at(1.0).transform_point3(Vec3::ZERO);
        assert!((q - Vec3::new(-2.0, 0.0, 2.0)).length() < 1e-5, "{q}");
    }

    #[test]
    fn bad_paths_say_what_is_wrong() {
        assert!(parse("torch").unwrap_err().contains("NAME=VX,VY,VZ"));
        assert!(parse("torch=1,2").unwrap_err().contains("three numbers"));
        assert!(
            parse("torch=circle:0,1")
                .unwrap_err()
                .contains("more than 0")
        );
        assert!(
            parse("torch=1,x,2")
                .unwrap_err()
                .contains("`x` is not a number")
        );
        assert!(parse("torch=1,inf,2").unwrap_err().contains("not a finite"));
    }
}
