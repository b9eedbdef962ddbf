//! `tetvr view --script FILE`: UI actions replayed in order, one per line, each doing what the control
//! or key of the same name does (`#` starts a comment). For tests, demos and reproducible bug reports.
//!
//! ```text
//! orbit 30 -10          turn 30 degrees around the up axis, tilt 10 degrees down (a mouse drag)
//! pan 20 0              move the focal point 20 pixels, as a right-button drag
//! dolly 0.8             move the eye to 0.8 of its distance (the wheel)
//! reset                 the starting camera (R)
//! size 320x240          the image size
//! field p               the field (quality:* too)
//! tf cool-warm          the colour map
//! range 0.1 0.9         the colour range, values or percentiles (p2 p98)
//! scale log             linear or log
//! cell-to-point on      a cell field as a point field (on or off), which can have isosurfaces
//! opacity 0.4           the opacity at the top of the range
//! iso add 0.5           an isosurface; `iso set 1 0.6` moves the first; `iso clear`
//! context outline       none, surface or outline
//! method project-mpvo   raycast, project-mpvo, project-centroid or reference
//! backend gpu           cpu, gpu or auto
//! quality min_dihedral<5   quality mode with this test; `quality off` leaves it
//! wait                  until the full-resolution frame of the view is shown
//! sleep 50              let 50 ms pass, rendering (between orbits: a drag at the speed of the script)
//! measure               the error against the f64 reference for the view (E)
//! screenshot            write the view as `render` would, to --output (S)
//! flags OUT.txt         write the command that gives the view (`render` and its flags), one word per line
//! quit
//! ```

use super::state::{Method, View};
use crate::cli::quality::{parse_predicate, Predicate};
use crate::cli::render::{parse_context, parse_iso};
use crate::cli::scene::{parse_range, parse_size};
use std::path::{Path, PathBuf};
use tetvr::optics::context::ContextKind;
use tetvr::optics::IsoLayer;

#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    Orbit(f64, f64),
    Pan(f64, f64),
    Dolly(f64),
    Reset,
    Size(u32, u32),
    Field(String),
    Tf(String),
    Range(String),
    Step(usize),
    Scale(String),
    CellToPoint(bool),
    Opacity(f64),
    IsoAdd(f64),
    IsoSet(usize, f64),
    IsoClear,
    Context(ContextKind),
    Method(Method),
    Backend(String),
    Quality(Option<Predicate>),
    Wait,
    Sleep(f64),
    Measure,
    Screenshot,
    Flags(PathBuf),
    Quit,
}

/// What an action asks of the window beyond a change of the view.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    None,
    Wait,
    Sleep(std::time::Duration),
    Measure,
    Screenshot,
    Flags(PathBuf),
    Quit,
}

/// The actions of a script file, or an error naming the file, the line and what is wrong.
pub fn read(path: &Path) -> anyhow::Result<Vec<Action>> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: cannot read the script: {e}", path.display()))?;
    parse(&text).map_err(|(line, e)| anyhow::anyhow!("{}:{line}: {e}", path.display()))
}

pub fn parse(text: &str) -> Result<Vec<Action>, (usize, String)> {
    let mut actions = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if !line.is_empty() {
            actions.push(parse_line(line).map_err(|e| (i + 1, e))?);
        }
    }
    Ok(actions)
}

fn parse_line(line: &str) -> Result<Action, String> {
    let (word, rest) = line.split_once(char::is_whitespace).map(|(w, r)| (w, r.trim())).unwrap_or((line, ""));
    let numbers = |n: usize| -> Result<Vec<f64>, String> {
        let v: Vec<f64> = rest.split_whitespace().map(|x| x.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("'{x}' is not a number"))).collect::<Result<_, _>>()?;
        if v.len() == n { Ok(v) } else { Err(format!("{word} takes {n} number{}", if n == 1 { "" } else { "s" })) }
    };
    let text = || if rest.is_empty() { Err(format!("{word} needs a value")) } else { Ok(rest.to_string()) };
    Ok(match word {
        "orbit" => numbers(2).map(|v| Action::Orbit(v[0], v[1]))?,
        "pan" => numbers(2).map(|v| Action::Pan(v[0], v[1]))?,
        "dolly" => numbers(1).and_then(|v| if v[0] > 0.0 { Ok(Action::Dolly(v[0])) } else { Err("dolly takes a positive factor".into()) })?,
        "reset" => Action::Reset,
        "size" => parse_size(rest).map(|(w, h)| Action::Size(w, h))?,
        "field" => Action::Field(text()?),
        "step" => rest.parse().map(Action::Step).map_err(|_| format!("'{rest}': step takes a step number (0-based)"))?,
        "tf" => Action::Tf(text()?),
        "range" => {
            let spec = rest.split_whitespace().collect::<Vec<_>>().join(":");
            parse_range(&spec)?;
            Action::Range(spec)
        }
        "scale" if rest == "linear" || rest == "log" => Action::Scale(rest.into()),
        "scale" => return Err("scale is linear or log".into()),
        "cell-to-point" if rest == "on" || rest == "off" => Action::CellToPoint(rest == "on"),
        "cell-to-point" => return Err("cell-to-point is on or off".into()),
        "opacity" => numbers(1).and_then(|v| if (0.0..=1.0).contains(&v[0]) { Ok(Action::Opacity(v[0])) } else { Err("opacity is 0..1".into()) })?,
        "iso" => match rest.split_whitespace().collect::<Vec<_>>()[..] {
            ["add", v] => Action::IsoAdd(v.parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| format!("'{v}' is not a number"))?),
            ["set", i, v] => {
                let i: usize = i.parse().ok().filter(|&i| i >= 1).ok_or_else(|| format!("'{i}': isosurfaces are numbered from 1"))?;
                Action::IsoSet(i, v.parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| format!("'{v}' is not a number"))?)
            }
            ["clear"] => Action::IsoClear,
            _ => return Err("iso add VALUE, iso set N VALUE or iso clear".into()),
        },
        "context" => Action::Context(parse_context(rest)?),
        "method" => Action::Method(Method::parse(rest).ok_or_else(|| format!("'{rest}': the methods are {}", Method::ALL.map(Method::name).join(", ")))?),
        "backend" if ["cpu", "gpu", "auto"].contains(&rest) => Action::Backend(rest.into()),
        "backend" => return Err("backend is cpu, gpu or auto".into()),
        "quality" if rest == "off" => Action::Quality(None),
        "quality" => Action::Quality(Some(parse_predicate(rest)?)),
        "wait" => Action::Wait,
        "sleep" => numbers(1).and_then(|v| if (0.0..=600_000.0).contains(&v[0]) { Ok(Action::Sleep(v[0])) } else { Err("sleep takes 0 to 600000 ms".into()) })?,
        "measure" => Action::Measure,
        "screenshot" => Action::Screenshot,
        "flags" => Action::Flags(PathBuf::from(text()?)),
        "quit" => Action::Quit,
        other => return Err(format!("unknown action '{other}' (see `tetvr view --help`)")),
    })
}

/// The colours new isosurfaces take in turn (sRGB).
pub const NEW_ISO_COLOURS: [&str; 4] = ["orange", "#3366ff", "green", "red"];

/// A new isosurface at `value`: the next colour in turn, opaque for the first, translucent after.
pub fn new_iso(value: f64, existing: usize) -> IsoLayer {
    let opacity = if existing == 0 { 1.0 } else { 0.4 };
    parse_iso(&format!("{value}:{}:{opacity}", NEW_ISO_COLOURS[existing % NEW_ISO_COLOURS.len()])).expect("valid colours")
}

/// Do `action` to `view` as its control would; what is left for the window comes back.
pub fn apply(view: &mut View, action: &Action) -> Effect {
    match action.clone() {
        Action::Orbit(az, el) => view.move_camera(|o| o.rotate(az, el)),
        Action::Pan(dx, dy) => view.pan(dx, dy),
        Action::Dolly(f) => view.dolly(f),
        Action::Reset => view.reset_camera(),
        Action::Size(w, h) => view.edit(|a| a.scene.view.size = (w, h)),
        Action::Field(f) => view.set_field(f),
        Action::Step(k) => view.set_step(k),
        Action::Tf(t) => view.edit(|a| a.scene.tf = t),
        Action::Range(spec) => view.edit(|a| a.scene.range = parse_range(&spec).ok()),
        Action::Scale(s) => view.edit(|a| a.scene.scale = s),
        Action::CellToPoint(on) => view.set_cell_to_point(on),
        Action::Opacity(o) => view.edit(|a| a.scene.max_opacity = o),
        Action::IsoAdd(v) => view.edit(|a| a.isos.push(new_iso(v, a.isos.len()))),
        Action::IsoSet(i, v) => view.edit(|a| {
            if let Some(iso) = a.isos.get_mut(i - 1) {
                iso.value = v;
            }
        }),
        Action::IsoClear => view.edit(|a| a.isos.clear()),
        Action::Context(c) => view.set_context(c),
        Action::Method(m) => view.set_method(m),
        Action::Backend(b) => view.edit(|a| a.backend = b),
        Action::Quality(p) => view.set_quality(p),
        Action::Wait => return Effect::Wait,
        Action::Sleep(ms) => return Effect::Sleep(std::time::Duration::from_secs_f64(ms / 1e3)),
        Action::Measure => return Effect::Measure,
        Action::Screenshot => return Effect::Screenshot,
        Action::Flags(p) => return Effect::Flags(p),
        Action::Quit => return Effect::Quit,
    }
    Effect::None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_script_reads_every_action_and_names_the_line_of_a_bad_one() {
        let text = "# a tour\norbit 30 -10\npan 5 0\ndolly 0.8\nrange p2 p98\nrange 0 1.5\niso add 0.5  # inside\niso set 1 0.6\n\
                    method project-centroid\nbackend gpu\nquality min_dihedral<5\nquality off\ncontext none\nsize 64x48\nwait\nsleep 25\nmeasure\nscreenshot\nflags f.txt\nquit\n";
        let actions = parse(text).unwrap();
        assert_eq!(actions.len(), 19);
        assert_eq!(actions[0], Action::Orbit(30.0, -10.0));
        assert_eq!(actions[3], Action::Range("p2:p98".into()));
        assert_eq!(actions[7], Action::Method(Method::ProjectCentroid));
        for (bad, line, says) in [("orbit 1\n", 1, "2 numbers"), ("\n\nspin 3\n", 3, "unknown action 'spin'"), ("range a b\n", 1, "not a number"), ("method splat\n", 1, "the methods are"), ("iso set 0 1\n", 1, "numbered from 1"), ("quality foo<1\n", 1, "unknown metric")] {
            let (at, e) = parse(bad).unwrap_err();
            assert_eq!(at, line, "{bad:?}");
            assert!(e.contains(says), "{bad:?}: {e}");
        }
    }
}
