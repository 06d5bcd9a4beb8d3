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

/// An attribute of a rule: its name, what it holds, and whether urdf-rs requires it.
type Attribute = (&'static str, Kind, bool);

/// What an element at a path must have: attributes and child elements.
struct Rule {
    attributes: &'static [Attribute],
    children: &'static [&'static str],
}

const ORIGIN: Rule = Rule {
    attributes: &[
        ("xyz", Kind::Numbers(3), false),
        ("rpy", Kind::Numbers(3), false),
    ],
    children: &[],
};
const MASS: Rule = Rule {
    attributes: &[("value", Kind::Number, true)],
    children: &[],
};
const INERTIA: Rule = Rule {
    attributes: &[
        ("ixx", Kind::Number, true),
        ("ixy", Kind::Number, true),
        ("ixz", Kind::Number, true),
        ("iyy", Kind::Number, true),
        ("iyz", Kind::Number, true),
        ("izz", Kind::Number, true),
    ],
    children: &[],
};
const SHAPE: Rule = Rule {
    attributes: &[],
    children: &["geometry"],
};
const MATERIAL: Rule = Rule {
    attributes: &[("name", Kind::Text, true)],
    children: &[],
};
const LINK_NAME: Rule = Rule {
    attributes: &[("link", Kind::Text, true)],
    children: &[],
};
const RADIUS_LENGTH: Rule = Rule {
    attributes: &[
        ("radius", Kind::Number, true),
        ("length", Kind::Number, true),
    ],
    children: &[],
};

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
    let tags: Vec<&str> = path.iter().map(String::as_str).collect();
    let geometry = |shape: &str| match shape {
        "box" => Some(Rule {
            attributes: &[("size", Kind::Numbers(3), true)],
            children: &[],
        }),
        "cylinder" | "capsule" => Some(RADIUS_LENGTH),
        "sphere" => Some(Rule {
            attributes: &[("radius", Kind::Number, true)],
            children: &[],
        }),
        "mesh" => Some(Rule {
            attributes: &[
                ("filename", Kind::Text, true),
                ("scale", Kind::Numbers(3), false),
            ],
            children: &[],
        }),
        _ => None,
    };
    Some(match tags.as_slice() {
        ["robot", "link"] => Rule {
            attributes: &[("name", Kind::Text, true)],
            children: &[],
        },
        ["robot", "link", "inertial"] => Rule {
            attributes: &[],
            children: &["mass", "inertia"],
        },
        ["robot", "link", "inertial" | "visual" | "collision", "origin"]
        | ["robot", "joint", "origin"] => ORIGIN,
        ["robot", "link", "inertial", "mass"] => MASS,
        ["robot", "link", "inertial", "inertia"] => INERTIA,
        ["robot", "link", "visual" | "collision"] => SHAPE,
        ["robot", "link", "visual" | "collision", "geometry", shape] => geometry(shape)?,
        ["robot", "material"] | ["robot", "link", "visual", "material"] => MATERIAL,
        ["robot", .., "material", "color"] => Rule {
            attributes: &[("rgba", Kind::Numbers(4), true)],
            children: &[],
        },
        ["robot", .., "material", "texture"] => Rule {
            attributes: &[("filename", Kind::Text, true)],
            children: &[],
        },
        ["robot", "joint"] => Rule {
            attributes: &[("name", Kind::Text, true), ("type", Kind::Text, true)],
            children: &["parent", "child"],
        },
        ["robot", "joint", "parent" | "child"] => LINK_NAME,
        ["robot", "joint", "axis"] => Rule {
            attributes: &[("xyz", Kind::Numbers(3), true)],
            children: &[],
        },
        ["robot", "joint", "limit"] => Rule {
            attributes: &[
                ("lower", Kind::Number, false),
                ("upper", Kind::Number, false),
                ("effort", Kind::Number, false),
                ("velocity", Kind::Number, true),
            ],
            children: &[],
        },
        ["robot", "joint", "mimic"] => Rule {
            attributes: &[
                ("joint", Kind::Text, true),
                ("multiplier", Kind::Number, false),
                ("offset", Kind::Number, false),
            ],
            children: &[],
        },
        ["robot", "joint", "safety_controller"] => Rule {
            attributes: &[
                ("soft_lower_limit", Kind::Number, false),
                ("soft_upper_limit", Kind::Number, false),
                ("k_position", Kind::Number, false),
                ("k_velocity", Kind::Number, true),
            ],
            children: &[],
        },
        ["robot", "joint", "calibration"] => Rule {
            attributes: &[
                ("rising", Kind::Number, false),
                ("falling", Kind::Number, false),
            ],
            children: &[],
        },
        ["robot", "joint", "dynamics"] => Rule {
            attributes: &[
                ("damping", Kind::Number, false),
                ("friction", Kind::Number, false),
            ],
            children: &[],
        },
        _ => return None,
    })
}

/// An open element: its tag, its `name` attribute, the line it starts on, the children seen.
struct Open {
    tag: String,
    name: Option<String>,
    line: usize,
    children: Vec<String>,
}

/// The first place in `text` that breaks the schema urdf-rs reads, as `line N: <element
/// path>: what is wrong`; `None` if none is found (the parser's own message then stands).
pub(super) fn locate(text: &str) -> Option<String> {
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<Open> = Vec::new();
    loop {
        let before = reader.buffer_position() as usize;
        let line = line_of(text, before);
        match reader.read_event() {
            Err(e) => {
                let at = line_of(text, reader.error_position() as usize);
                return Some(format!("line {at}: malformed XML: {e}"));
            }
            Ok(Event::Eof) => return None,
            Ok(Event::Start(e)) => {
                let open = opened(&e, line);
                if let Some(problem) = check_element(&stack, &open, &e) {
                    return Some(problem);
                }
                if let Some(parent) = stack.last_mut() {
                    parent.children.push(open.tag.clone());
                }
                stack.push(open);
            }
            Ok(Event::Empty(e)) => {
                let open = opened(&e, line);
                if let Some(problem) = check_element(&stack, &open, &e) {
                    return Some(problem);
                }
                if let Some(parent) = stack.last_mut() {
                    parent.children.push(open.tag.clone());
                }
                stack.push(open);
                if let Some(problem) = check_children(&stack) {
                    return Some(problem);
                }
                stack.pop();
            }
            Ok(Event::End(_)) => {
                if let Some(problem) = check_children(&stack) {
                    return Some(problem);
                }
                stack.pop();
            }
            Ok(_) => {}
        }
    }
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

fn opened(e: &BytesStart, line: usize) -> Open {
    Open {
        tag: String::from_utf8_lossy(e.name().as_ref()).into_owned(),
        name: attribute(e, "name"),
        line,
        children: Vec::new(),
    }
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
    let at = |problem: String| format!("line {}: {}: {problem}", open.line, place(stack, open));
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

/// The innermost open element's required children, checked as it closes.
fn check_children(stack: &[Open]) -> Option<String> {
    let (open, ancestors) = stack.split_last()?;
    let rule = rule(&path(ancestors, open))?;
    let missing = rule
        .children
        .iter()
        .find(|c| !open.children.iter().any(|seen| seen == *c))?;
    Some(format!(
        "line {}: {}: missing the child element <{missing}>",
        open.line,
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
