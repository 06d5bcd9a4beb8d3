//! Where a URDF the parser (urdf-rs) refuses goes wrong: its messages name a missing field or
//! a bad number but not the element, so the text is walked again, element by element, against
//! the parts of the URDF schema urdf-rs requires. The first element that breaks a rule is
//! reported with its line and its named ancestors (`line 7: <joint name="elbow"> <parent>:
//! missing the attribute link`). Elements outside the schema (`<transmission>`, `<gazebo>`)
//! are not judged.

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
fn rule(path: &[String]) -> Option<Rule> {
    use Kind::{Number, Numbers, Text};
    let tags: Vec<&str> = path.iter().map(String::as_str).collect();
    Some(match tags.as_slice() {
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
        ["robot", .., "material", "color"] => attributes(&[("rgba", Numbers(4), REQUIRED)]),
        ["robot", .., "material", "texture"] => attributes(&[("filename", Text, REQUIRED)]),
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

/// An open element: its tag, its `name` attribute, where it starts (byte offset), the
/// children seen.
struct Open {
    tag: String,
    name: Option<String>,
    offset: usize,
    children: Vec<String>,
}

/// The first place in `text` that breaks the schema urdf-rs reads, as `line N: <element
/// path>: what is wrong`; `None` if none is found (the parser's own message then stands).
pub(super) fn locate(text: &str) -> Option<String> {
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<Open> = Vec::new();
    loop {
        let offset = reader.buffer_position() as usize;
        let problem = match reader.read_event() {
            Err(e) => {
                let at = line_of(text, reader.error_position() as usize);
                Some(format!("line {at}: malformed XML: {e}"))
            }
            Ok(Event::Eof) => return None,
            Ok(Event::Start(e)) => enter(&mut stack, &e, offset, text),
            Ok(Event::Empty(e)) => {
                enter(&mut stack, &e, offset, text).or_else(|| leave(&mut stack, text))
            }
            Ok(Event::End(_)) => leave(&mut stack, text),
            Ok(_) => None,
        };
        if problem.is_some() {
            return problem;
        }
    }
}

/// Opens the element `e` (starting at byte `offset`) inside the open ones: its attributes
/// checked, its tag counted as a child of its parent.
fn enter(stack: &mut Vec<Open>, e: &BytesStart, offset: usize, text: &str) -> Option<String> {
    let open = Open {
        tag: String::from_utf8_lossy(e.name().as_ref()).into_owned(),
        name: attribute(e, "name"),
        offset,
        children: Vec::new(),
    };
    if let Some(problem) = check_element(stack, &open, e) {
        return Some(format!("line {}: {problem}", line_of(text, offset)));
    }
    if let Some(parent) = stack.last_mut() {
        parent.children.push(open.tag.clone());
    }
    stack.push(open);
    None
}

/// Closes the innermost open element, its required children checked.
fn leave(stack: &mut Vec<Open>, text: &str) -> Option<String> {
    let problem = check_children(stack)
        .map(|(offset, problem)| format!("line {}: {problem}", line_of(text, offset)));
    stack.pop();
    problem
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

/// An attribute's value, unescaped (`None` if absent or unreadable).
fn attribute(e: &BytesStart, key: &str) -> Option<String> {
    let a = e.try_get_attribute(key).ok()??;
    Some(a.unescape_value().ok()?.into_owned())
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

fn path(stack: &[Open], open: &Open) -> Vec<String> {
    stack
        .iter()
        .chain(std::iter::once(open))
        .map(|o| o.tag.clone())
        .collect()
}

/// The element's attributes against its rule.
fn check_element(stack: &[Open], open: &Open, e: &BytesStart) -> Option<String> {
    let rule = rule(&path(stack, open))?;
    let at = |problem: String| format!("{}: {problem}", place(stack, open));
    for &(key, kind, required) in rule.attributes {
        let Some(value) = attribute(e, key) else {
            if required {
                return Some(at(format!("missing the attribute {key}")));
            }
            continue;
        };
        let numbers = |v: &str| v.split_whitespace().map(str::parse::<f64>).collect();
        let bad = match kind {
            Kind::Text => None,
            Kind::Number => value
                .trim()
                .parse::<f64>()
                .is_err()
                .then(|| "one number".to_string()),
            Kind::Numbers(n) => {
                let parsed: Result<Vec<f64>, _> = numbers(&value);
                (!parsed.is_ok_and(|v| v.len() == n))
                    .then(|| format!("{n} numbers separated by spaces"))
            }
        };
        if let Some(expected) = bad {
            return Some(at(format!("{key}=\"{value}\" is not {expected}")));
        }
    }
    if open.tag == "joint" && stack.len() == 1 {
        let kind = attribute(e, "type").unwrap_or_default();
        if !JOINT_TYPES.contains(&kind.as_str()) {
            return Some(at(format!(
                "type=\"{kind}\" is not a joint type ({})",
                JOINT_TYPES.join(", ")
            )));
        }
    }
    None
}

/// The innermost open element's required children, checked as it closes: where it starts
/// and what is missing.
fn check_children(stack: &[Open]) -> Option<(usize, String)> {
    let (open, ancestors) = stack.split_last()?;
    let rule = rule(&path(ancestors, open))?;
    let missing = rule
        .children
        .iter()
        .find(|c| !open.children.iter().any(|seen| seen == *c))?;
    Some((
        open.offset,
        format!(
            "{}: missing the child element <{missing}>",
            place(ancestors, open)
        ),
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
        let e = located("<robot name=\"r\">\n<link name=\"a\">\n</robot>");
        assert!(e.starts_with("line 3: malformed XML"), "{e}");
    }
}
