use thiserror::Error;

/// What is wrong with a robot model, naming the element and the fix.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// Two joints or two frames share a name.
    #[error("duplicate {what} name '{name}': every {what} needs a unique name")]
    DuplicateName {
        /// "joint" or "frame".
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A parent named by a joint or frame does not exist (or comes later in the tree).
    #[error("{what} '{name}' names parent '{parent}', which is not defined before it")]
    UnknownParent {
        /// "joint" or "frame".
        what: &'static str,
        /// The child's name.
        name: String,
        /// The missing parent.
        parent: String,
    },
    /// A numeric field is out of range or not finite.
    #[error("{element} '{name}': {field} = {value} is invalid: expected {expected}")]
    BadValue {
        /// The kind of element ("joint", "link", "frame").
        element: &'static str,
        /// Its name.
        name: String,
        /// The field.
        field: &'static str,
        /// The rejected value, as text.
        value: String,
        /// What would be accepted.
        expected: &'static str,
    },
    /// The URDF could not be parsed or read.
    #[error("{file}: cannot read URDF: {message}")]
    Urdf {
        /// The file (or `"<string>"`).
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A value in a URDF file is out of range or not finite.
    #[error("{file}: {element}: {attribute} is invalid: expected {expected}")]
    BadUrdfValue {
        /// The file (or `"<string>"`).
        file: String,
        /// The element and its name, e.g. "joint 'j1'" or "link 'l1'".
        element: String,
        /// The tags and attribute holding the value, with the value as ambidex read it, e.g.
        /// `<origin xyz="0 NaN 0">` or `<inertial><mass value="-1">`.
        attribute: String,
        /// What would be accepted, and how to fix it.
        expected: &'static str,
    },
    /// A URDF feature ambidex does not support.
    #[error("{file}: joint '{joint}' has type '{kind}', which ambidex does not support; use revolute, continuous, prismatic or fixed")]
    UnsupportedJoint {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// The URDF has no joint that moves.
    #[error("{file}: the robot has no movable joint (revolute, continuous or prismatic), so it has no configuration q; add one, or check that the <joint> elements are inside <robot>")]
    NoMovableJoint {
        /// The file.
        file: String,
    },
    /// The URDF's links do not form a tree.
    #[error("{file}: {message}")]
    NotATree {
        /// The file.
        file: String,
        /// What is wrong (cycle, several roots, a link with two parents, ...).
        message: String,
    },
    /// A name was looked up that the model does not have.
    #[error("the model has no {what} named '{name}'; known: {known}")]
    UnknownName {
        /// "joint" or "frame".
        what: &'static str,
        /// The name asked for.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
    /// A vector has the wrong length for the model.
    #[error("{what} has {got} entries, the model needs {expected}")]
    WrongLength {
        /// What vector ("q", "v", ...).
        what: &'static str,
        /// Its length.
        got: usize,
        /// The model's number of joints.
        expected: usize,
    },
}
