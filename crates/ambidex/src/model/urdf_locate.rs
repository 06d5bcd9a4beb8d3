//! Where a URDF the parser (urdf-rs) refuses goes wrong: its messages name a missing field or
//! a bad number but not the element, so the text is walked again, element by element, against
//! the parts of the URDF schema urdf-rs requires. Of the elements that break a rule, the one
//! urdf-rs meets first (it reads the links, then the joints, then the materials) is reported
//! with its line and its named ancestors (`line 7: <joint name="elbow"> <parent>: missing the
//! attribute link`). Elements outside the schema (`<transmission>`, `<gazebo>`, anything
//! deeper than its deepest rule) are not judged, and values are read as urdf-rs reads them.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// What an attribute holds.
#[derive(Clone, Copy)]
enum Kind {
    /// Any text.
    Text,
    /// One number.
    Number,
    /// This many numbers, space separated.
    Numbers(usize),
}

/// An attribute of a rule: its name, what it holds, and whether urdf-rs requires it
/// ([`REQUIRED`] or [`OPTIONAL`]).
type Attribute = (&'static str, Kind, bool);
const REQUIRED: bool = true;
const OPTIONAL: bool = false;

/// What an element at a path must have: attributes and child elements.
struct Rule {
    attributes: &'static [Attribute],
    children: &'static [&'static str],
}

/// A rule on attributes alone.
const fn attributes(attributes: &'static [Attribute]) -> Rule {
    Rule {
        attributes,
        children: &[],
    }
}

/// A rule on child elements alone.
const fn children(children: &'static [&'static str]) -> Rule {
    Rule {
        attributes: &[],
        children,
    }
}

/// The joint types urdf-rs reads.
const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// The rule of the element at `path` (tag names from the root), if the schema has one.
fn rule(path: &[&str]) -> Option<Rule> {
    use Kind::{Number, Numbers, Text};
    Some(match path {
        ["robot", "link"] => attributes(&[("name", Text, REQUIRED)]),
        ["robot", "link", "inertial"] => children(&["mass", "inertia"]),
        ["robot", "link", "inertial" | "visual" | "collision", "origin"]
        | ["robot", "joint", "origin"] => {
            attributes(&[("xyz", Numbers(3), OPTIONAL), ("rpy", Numbers(3), OPTIONAL)])
        }
        ["robot", "link", "inertial", "mass"] => attributes(&[("value", Number, REQUIRED)]),
        ["robot", "link", "inertial", "inertia"] => attributes(&[
            ("ixx", Number, REQUIRED),
            ("ixy", Number, REQUIRED),
            ("ixz", Number, REQUIRED),
            ("iyy", Number, REQUIRED),
            ("iyz", Number, REQUIRED),
            ("izz", Number, REQUIRED),
        ]),
        ["robot", "link", "visual" | "collision"] => children(&["geometry"]),
        ["robot", "link", "visual" | "collision", "geometry", shape] => match *shape {
            "box" => attributes(&[("size", Numbers(3), REQUIRED)]),
            "cylinder" | "capsule" => {
                attributes(&[("radius", Number, REQUIRED), ("length", Number, REQUIRED)])
            }
            "sphere" => attributes(&[("radius", Number, REQUIRED)]),
            "mesh" => attributes(&[
                ("filename", Text, REQUIRED),
                ("scale", Numbers(3), OPTIONAL),
            ]),
            _ => return None,
        },
        ["robot", "material"] | ["robot", "link", "visual", "material"] => {
            attributes(&[("name", Text, REQUIRED)])
        }
        ["robot", "material", "color"] | ["robot", "link", "visual", "material", "color"] => {
            attributes(&[("rgba", Numbers(4), REQUIRED)])
        }
        ["robot", "material", "texture"] | ["robot", "link", "visual", "material", "texture"] => {
            attributes(&[("filename", Text, REQUIRED)])
        }
        ["robot", "joint"] => Rule {
            attributes: &[("name", Text, REQUIRED), ("type", Text, REQUIRED)],
            children: &["parent", "child"],
        },
        ["robot", "joint", "parent" | "child"] => attributes(&[("link", Text, REQUIRED)]),
        ["robot", "joint", "axis"] => attributes(&[("xyz", Numbers(3), REQUIRED)]),
        ["robot", "joint", "limit"] => attributes(&[
            ("lower", Number, OPTIONAL),
            ("upper", Number, OPTIONAL),
            ("effort", Number, OPTIONAL),
            ("velocity", Number, REQUIRED),
        ]),
        ["robot", "joint", "mimic"] => attributes(&[
            ("joint", Text, REQUIRED),
            ("multiplier", Number, OPTIONAL),
            ("offset", Number, OPTIONAL),
        ]),
        ["robot", "joint", "safety_controller"] => attributes(&[
            ("soft_lower_limit", Number, OPTIONAL),
            ("soft_upper_limit", Number, OPTIONAL),
            ("k_position", Number, OPTIONAL),
            ("k_velocity", Number, REQUIRED),
        ]),
        ["robot", "joint", "calibration"] => {
            attributes(&[("rising", Number, OPTIONAL), ("falling", Number, OPTIONAL)])
        }
        ["robot", "joint", "dynamics"] => attributes(&[
            ("damping", Number, OPTIONAL),
            ("friction", Number, OPTIONAL),
        ]),
        _ => return None,
    })
}

/// The deepest nesting of elements read (a URDF nests about 6 deep): the parser recurses
/// once per level, so a file nested tens of thousands deep would overflow the stack.
pub(super) const MAX_DEPTH: usize = 1000;

/// Where `text` nests elements deeper than [`MAX_DEPTH`], as `line N: ...`; `None` if it
/// does not (or is malformed: the parser then says so).
pub(super) fn too_deep(text: &str) -> Option<String> {
    let mut reader = Reader::from_str(text);
    let mut depth = 0usize;
    loop {
        let offset = reader.buffer_position() as usize;
        match reader.read_event() {
            Ok(Event::Start(_)) => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Some(format!(
                        "line {}: elements nested more than {MAX_DEPTH} deep; a URDF nests a few \
                         levels (robot, link, visual, geometry, box)",
                        line_of(text, offset)
                    ));
                }
            }
            Ok(Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(Event::Eof) | Err(_) => return None,
            Ok(_) => {}
        }
    }
}

/// An open element: its tag, its `name` attribute, where it starts (byte offset), the
/// children seen.
struct Open {
    tag: String,
    name: Option<String>,
    offset: usize,
    children: Vec<String>,
}

/// The deepest path a rule has (`robot/link/visual/geometry/box`): deeper elements are not
/// judged, so a walk costs the same at any depth.
const DEEPEST_RULE: usize = 5;

/// A problem found: when urdf-rs meets it (its order: links, their collisions after their
/// visuals and inertials, then joints, then materials; within, the byte where the problem
/// shows: an element's start for its attributes, its end for a missing child), the byte
/// where the element starts, and the message without its line.
struct Problem {
    order: (u8, u8, usize),
    start: usize,
    message: String,
}

/// The place in `text` that urdf-rs refuses first, as `line N: <element path>: what is
/// wrong`; `None` if no rule is broken (the parser's own message then stands).
pub(super) fn locate(text: &str) -> Option<String> {
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<Open> = Vec::new();
    let mut problems: Vec<Problem> = Vec::new();
    loop {
        let offset = reader.buffer_position() as usize;
        match reader.read_event() {
            Err(e) => {
                // urdf-rs parses the XML first: a malformed file fails there.
                let at = line_of(text, reader.error_position() as usize);
                return Some(format!("line {at}: malformed XML: {e}"));
            }
            Ok(Event::Eof) => break,
            Ok(Event::Start(e)) => enter(&mut stack, &e, offset, &mut problems),
            Ok(Event::Empty(e)) => {
                enter(&mut stack, &e, offset, &mut problems);
                leave(&mut stack, offset, &mut problems);
            }
            Ok(Event::End(_)) => leave(&mut stack, offset, &mut problems),
            Ok(_) => {}
        }
    }
    let first = problems.into_iter().min_by_key(|p| p.order)?;
    Some(format!(
        "line {}: {}",
        line_of(text, first.start),
        first.message
    ))
}

/// Opens the element `e` (starting at byte `offset`) inside the open ones: its attributes
/// checked, its tag counted as a child of its parent.
fn enter(stack: &mut Vec<Open>, e: &BytesStart, offset: usize, problems: &mut Vec<Problem>) {
    let open = Open {
        tag: String::from_utf8_lossy(e.name().as_ref()).into_owned(),
        name: attribute(e, "name").ok().flatten(),
        offset,
        children: Vec::new(),
    };
    if let Some(message) = check_element(stack, &open, e) {
        problems.push(Problem {
            order: order(stack, &open, offset),
            start: offset,
            message,
        });
    }
    if let Some(parent) = stack.last_mut() {
        parent.children.push(open.tag.clone());
    }
    stack.push(open);
}

/// Closes the innermost open element (its end at byte `end`), its required children checked.
fn leave(stack: &mut Vec<Open>, end: usize, problems: &mut Vec<Problem>) {
    if let Some((open, ancestors)) = stack.split_last() {
        if let Some(message) = check_children(ancestors, open) {
            problems.push(Problem {
                order: order(ancestors, open, end),
                start: open.offset,
                message,
            });
        }
    }
    stack.pop();
}

/// When urdf-rs meets a problem of the element `open` showing at byte `at` (see
/// [`Problem`]).
fn order(stack: &[Open], open: &Open, at: usize) -> (u8, u8, usize) {
    // The path below the root: the robot's child, then its child.
    let mut path = stack.iter().chain(std::iter::once(open)).skip(1);
    let group = match path.next().map(|o| o.tag.as_str()) {
        Some("link") => 0,
        Some("joint") => 1,
        _ => 2,
    };
    let collision = u8::from(path.next().is_some_and(|o| o.tag == "collision"));
    (group, collision, at)
}

/// The 1-based line of byte `offset`, skipping the whitespace that precedes an element.
fn line_of(text: &str, offset: usize) -> usize {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let start = text[offset..]
        .find(|c: char| !c.is_whitespace())
        .map_or(offset, |k| offset + k);
    1 + text.as_bytes()[..start]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// An attribute's value, unescaped: `Ok(None)` if absent, `Err` with the reason if it cannot
/// be read (an undefined entity, say).
fn attribute(e: &BytesStart, key: &str) -> Result<Option<String>, String> {
    let Some(a) = e.try_get_attribute(key).map_err(|e| e.to_string())? else {
        return Ok(None);
    };
    match a.unescape_value() {
        Ok(v) => Ok(Some(v.into_owned())),
        Err(e) => Err(e.to_string()),
    }
}

/// The element as the message names it: its named ancestors and itself,
/// `<joint name="elbow"> <limit>`.
fn place(stack: &[Open], open: &Open) -> String {
    stack
        .iter()
        .skip(1)
        .chain(std::iter::once(open))
        .map(|o| match &o.name {
            Some(n) => format!("<{} name=\"{n}\">", o.tag),
            None => format!("<{}>", o.tag),
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The rule of the element `open` inside `stack`, if the schema has one there.
fn rule_at(stack: &[Open], open: &Open) -> Option<Rule> {
    if stack.len() >= DEEPEST_RULE {
        return None;
    }
    let path: Vec<&str> = stack
        .iter()
        .chain(std::iter::once(open))
        .map(|o| o.tag.as_str())
        .collect();
    rule(&path)
}

/// Whether `value` is what an attribute of `kind` holds, as urdf-rs reads it: a vector is
/// its tokens that parse as numbers (others are skipped), so only their count matters.
fn holds(kind: Kind, value: &str) -> Result<(), String> {
    match kind {
        Kind::Text => Ok(()),
        Kind::Number => value
            .trim()
            .parse::<f64>()
            .map(|_| ())
            .map_err(|_| "one number".into()),
        Kind::Numbers(n) => {
            let numbers = value
                .split_whitespace()
                .filter(|s| s.parse::<f64>().is_ok())
                .count();
            if numbers == n {
                Ok(())
            } else {
                Err(format!(
                    "{n} numbers separated by spaces (it has {numbers})"
                ))
            }
        }
    }
}

/// The element's attributes against its rule.
fn check_element(stack: &[Open], open: &Open, e: &BytesStart) -> Option<String> {
    let rule = rule_at(stack, open)?;
    let at = |problem: String| format!("{}: {problem}", place(stack, open));
    for &(key, kind, required) in rule.attributes {
        let value = match attribute(e, key) {
            Err(why) => return Some(at(format!("the attribute {key} cannot be read: {why}"))),
            Ok(None) if required => return Some(at(format!("missing the attribute {key}"))),
            Ok(None) => continue,
            Ok(Some(v)) => v,
        };
        if let Err(expected) = holds(kind, &value) {
            return Some(at(format!("{key}=\"{value}\" is not {expected}")));
        }
    }
    if open.tag == "joint" && stack.len() == 1 {
        let kind = attribute(e, "type").ok().flatten().unwrap_or_default();
        if !JOINT_TYPES.contains(&kind.as_str()) {
            return Some(at(format!(
                "type=\"{kind}\" is not a joint type ({})",
                JOINT_TYPES.join(", ")
            )));
        }
    }
    None
}

/// The required children of `open` (inside `ancestors`), checked as it closes.
fn check_children(ancestors: &[Open], open: &Open) -> Option<String> {
    let rule = rule_at(ancestors, open)?;
    let missing = rule
        .children
        .iter()
        .find(|c| !open.children.iter().any(|seen| seen == *c))?;
    Some(format!(
        "{}: missing the child element <{missing}>",
        place(ancestors, open)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-link robot with `joint` as its one joint.
    fn robot(link: &str, joint: &str) -> String {
        format!("<robot name=\"r\">\n  <link name=\"a\"/>\n  {link}\n  {joint}\n</robot>\n")
    }

    const LINK: &str = "<link name=\"b\"/>";
    const JOINT: &str = "<joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><limit velocity=\"1\"/></joint>";

    fn located(text: &str) -> String {
        locate(text).unwrap_or_else(|| panic!("nothing found in {text}"))
    }

    #[test]
    fn a_well_formed_robot_has_nothing_to_report() {
        assert_eq!(locate(&robot(LINK, JOINT)), None);
        for text in [
            include_str!("../../../../../shared/models/two_gripper.urdf"),
            include_str!("../../../../../shared/models/arm_hand.urdf"),
            include_str!("../../../../../shared/models/dual_arm_hand.urdf"),
            include_str!("../../../../scenarios/arm_hand.urdf"),
        ] {
            assert_eq!(locate(text), None);
        }
        // Elements outside the schema are not judged.
        let extra = "<transmission name=\"t\"><joint name=\"j\"/></transmission>";
        assert_eq!(locate(&robot(LINK, &format!("{JOINT}{extra}"))), None);
    }

    #[test]
    fn a_file_nested_too_deep_is_refused_before_the_parser_recurses() {
        let deep = |n: usize| {
            robot(
                LINK,
                &format!(
                    "{JOINT}<gazebo>{}{}</gazebo>",
                    "<x>".repeat(n),
                    "</x>".repeat(n)
                ),
            )
        };
        assert_eq!(too_deep(&deep(MAX_DEPTH - 2)), None);
        let e = too_deep(&deep(MAX_DEPTH)).unwrap_or_default();
        assert!(
            e.starts_with("line 4: elements nested more than 1000 deep"),
            "{e}"
        );
    }

    #[test]
    fn the_element_and_its_line_are_named() {
        let e = located(&robot(
            LINK,
            &JOINT.replace("<parent link=\"a\"/>", "<parent/>"),
        ));
        assert_eq!(
            e,
            "line 4: <joint name=\"j\"> <parent>: missing the attribute link"
        );
        let e = located(&robot(
            LINK,
            &JOINT.replace("<limit", "<origin xyz=\"0 0\"/><limit"),
        ));
        assert!(
            e.contains("<joint name=\"j\"> <origin>: xyz=\"0 0\" is not 3 numbers"),
            "{e}"
        );
        let mass = "<link name=\"b\">\n<inertial><mass value=\"x\"/></inertial></link>";
        let e = located(&robot(mass, JOINT));
        assert_eq!(
            e,
            "line 4: <link name=\"b\"> <inertial> <mass>: value=\"x\" is not one number"
        );
        let no_inertia = "<link name=\"b\"><inertial><mass value=\"1\"/></inertial></link>";
        let e = located(&robot(no_inertia, JOINT));
        assert!(
            e.ends_with("<link name=\"b\"> <inertial>: missing the child element <inertia>"),
            "{e}"
        );
        let e = located(&robot(LINK, &JOINT.replace("revolute", "hinge")));
        assert!(e.contains("type=\"hinge\" is not a joint type"), "{e}");
        let e = located(&robot(LINK, &JOINT.replace("<child link=\"b\"/>", "")));
        assert!(e.ends_with("missing the child element <child>"), "{e}");
        let e = located(&robot(LINK, &JOINT.replace(" velocity=\"1\"", "")));
        assert!(
            e.ends_with("<limit>: missing the attribute velocity"),
            "{e}"
        );
        // A vector is its tokens that parse (urdf-rs skips the others).
        let unit = JOINT.replace("<limit", "<origin xyz=\"0 0 0.1 m\"/><limit");
        assert_eq!(locate(&robot(LINK, &unit)), None);
        let e = located(&robot(LINK, &unit.replace(" velocity=\"1\"", "")));
        assert!(
            e.ends_with("<limit>: missing the attribute velocity"),
            "{e}"
        );
        // Of two problems, the one urdf-rs meets first: the link's, after the joint.
        let e = located(&robot(no_inertia, &JOINT.replace(" velocity=\"1\"", "")));
        assert!(e.ends_with("missing the child element <inertia>"), "{e}");
        let e = located(&format!(
            "<robot name=\"r\">\n{}\n<link name=\"a\"/>\n{no_inertia}\n</robot>",
            JOINT.replace(" velocity=\"1\"", "")
        ));
        assert!(e.starts_with("line 4:") && e.contains("<inertia>"), "{e}");
        // Gazebo's materials are not urdf-rs's; an unreadable value is not a missing one.
        let gazebo = "<gazebo reference=\"a\"><material><color/></material></gazebo>";
        assert_eq!(locate(&robot(LINK, &format!("{JOINT}{gazebo}"))), None);
        let e = located(&robot("<link name=\"c&d\"/>", JOINT));
        assert!(e.contains("the attribute name cannot be read"), "{e}");
        let e = located("<robot name=\"r\">\n<link name=\"a\">\n</robot>");
        assert!(e.starts_with("line 3: malformed XML"), "{e}");
    }
}
