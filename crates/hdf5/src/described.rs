//! A result described as data: a group of named variables, each with its
//! dimensions, values and attributes, and its subgroups. This is the one
//! description of a result's layout (docs/output.md). `render` puts it into
//! an HDF5 file; the Python bindings hand it to xarray. Both therefore carry
//! the same names, units and attributes.

/// The value of an attribute, with the HDF5 type it is written as.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A real number (`f64`).
    Real(f64),
    /// A count (`u64`).
    Count(u64),
    /// A yes/no flag (`u8`, 0 or 1).
    Flag(bool),
    /// Text (variable-length UTF-8).
    Text(String),
}

/// A named attribute.
pub type Attribute = (String, Value);

/// The values of a variable, row-major.
#[derive(Clone, Debug, PartialEq)]
pub enum Data {
    /// Real numbers (`f64`).
    Real(Vec<f64>),
    /// Integers (`i32`), e.g. an index dimension.
    Integer(Vec<i32>),
    /// Text labels, e.g. the axes of a tensor.
    Text(Vec<String>),
}

impl Data {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Data::Real(v) => v.len(),
            Data::Integer(v) => v.len(),
            Data::Text(v) => v.len(),
        }
    }

    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A variable: a dataset of the file, a variable of an xarray `Dataset`.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name in the group.
    pub name: String,
    /// Its dimensions, in order. A variable whose one dimension is its own
    /// name is a coordinate (in HDF5, a dimension scale).
    pub dimensions: Vec<String>,
    /// Its shape, one length per dimension.
    pub shape: Vec<usize>,
    /// Its values, row-major.
    pub data: Data,
    /// Its attributes (`units`, `long_name`, `coordinates`, `comment`).
    pub attributes: Vec<Attribute>,
}

impl Variable {
    /// Whether the variable is the coordinate of its own dimension.
    pub fn is_coordinate(&self) -> bool {
        self.dimensions.len() == 1 && self.dimensions[0] == self.name
    }
}

/// A group: its attributes, variables and subgroups.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Described {
    /// The group's name in its parent.
    pub name: String,
    /// The group's attributes.
    pub attributes: Vec<Attribute>,
    /// The group's variables.
    pub variables: Vec<Variable>,
    /// The subgroups. Their variables' dimensions may be the coordinates of
    /// an enclosing group.
    pub groups: Vec<Described>,
}

impl Described {
    /// An empty group named `name`.
    pub fn named(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            ..Self::default()
        }
    }
}
