//! The data model of a CDF: data types, typed values, zVariables with their attributes, and
//! the global attributes.

/// The first two words of every uncompressed version-3 CDF.
pub const MAGIC: [u8; 8] = [0xCD, 0xF3, 0x00, 0x01, 0x00, 0x00, 0xFF, 0xFF];

/// Whether `bytes` (the first eight of a file, or more) begin a version-3 CDF, compressed or
/// not.
pub fn is_cdf(bytes: &[u8]) -> bool {
    bytes.len() >= 4 && bytes[..4] == MAGIC[..4]
}

/// A CDF data type, by the internal value the format gives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    /// 1-byte signed integer (`CDF_INT1`, `CDF_BYTE`).
    Int1,
    /// 2-byte signed integer.
    Int2,
    /// 4-byte signed integer.
    Int4,
    /// 8-byte signed integer.
    Int8,
    /// 1-byte unsigned integer.
    Uint1,
    /// 2-byte unsigned integer.
    Uint2,
    /// 4-byte unsigned integer.
    Uint4,
    /// IEEE single precision (`CDF_REAL4`, `CDF_FLOAT`).
    Real4,
    /// IEEE double precision (`CDF_REAL8`, `CDF_DOUBLE`).
    Real8,
    /// Milliseconds since 0000-01-01, as a double.
    Epoch,
    /// Nanoseconds of Terrestrial Time since J2000, as an 8-byte integer.
    Tt2000,
    /// Characters (`CDF_CHAR`, `CDF_UCHAR`).
    Char,
}

impl DataType {
    /// The type of the format's internal value `code`, if this reader knows it.
    pub fn from_code(code: i32) -> Option<DataType> {
        Some(match code {
            1 | 41 => DataType::Int1,
            2 => DataType::Int2,
            4 => DataType::Int4,
            8 => DataType::Int8,
            11 => DataType::Uint1,
            12 => DataType::Uint2,
            14 => DataType::Uint4,
            21 | 44 => DataType::Real4,
            22 | 45 => DataType::Real8,
            31 => DataType::Epoch,
            33 => DataType::Tt2000,
            51 | 52 => DataType::Char,
            _ => return None,
        })
    }

    /// The internal value the writer records.
    pub fn code(self) -> i32 {
        match self {
            DataType::Int1 => 1,
            DataType::Int2 => 2,
            DataType::Int4 => 4,
            DataType::Int8 => 8,
            DataType::Uint1 => 11,
            DataType::Uint2 => 12,
            DataType::Uint4 => 14,
            DataType::Real4 => 21,
            DataType::Real8 => 45,
            DataType::Epoch => 31,
            DataType::Tt2000 => 33,
            DataType::Char => 51,
        }
    }

    /// Bytes of one element.
    pub fn size(self) -> usize {
        match self {
            DataType::Int1 | DataType::Uint1 | DataType::Char => 1,
            DataType::Int2 | DataType::Uint2 => 2,
            DataType::Int4 | DataType::Uint4 | DataType::Real4 => 4,
            DataType::Int8 | DataType::Real8 | DataType::Epoch | DataType::Tt2000 => 8,
        }
    }

    /// Whether values of this type are read as [`Data::Float`].
    pub(super) fn is_float(self) -> bool {
        matches!(self, DataType::Real4 | DataType::Real8 | DataType::Epoch)
    }
}

/// The values of a variable or an attribute entry, flat, in record then row-major order.
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    /// Every floating-point type.
    Float(Vec<f64>),
    /// Every integer type and TT2000.
    Integer(Vec<i64>),
    /// Character values, each of the entry's or variable's number of elements.
    Text(Vec<String>),
    /// Values already encoded (IBMPC, the writer's encoding) in a file, copied into the CDF
    /// as it is written: a variable of any length without holding it in memory.
    Stored {
        /// How many values the file holds.
        values: usize,
        /// The file.
        path: std::path::PathBuf,
    },
}

impl Data {
    /// How many values (strings count one each).
    pub fn len(&self) -> usize {
        match self {
            Data::Float(v) => v.len(),
            Data::Integer(v) => v.len(),
            Data::Text(v) => v.len(),
            Data::Stored { values, .. } => *values,
        }
    }

    /// Whether there is no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values as numbers, for a numeric type.
    pub fn as_f64(&self) -> Option<Vec<f64>> {
        match self {
            Data::Float(v) => Some(v.clone()),
            Data::Integer(v) => Some(v.iter().map(|x| *x as f64).collect()),
            Data::Text(_) | Data::Stored { .. } => None,
        }
    }

    /// The text of a one-string entry.
    pub fn as_text(&self) -> Option<&str> {
        match self {
            Data::Text(v) if v.len() == 1 => Some(&v[0]),
            _ => None,
        }
    }
}

/// Typed values: an attribute entry, a pad value or a variable's records.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    /// The CDF data type.
    pub data_type: DataType,
    /// The values.
    pub data: Data,
}

impl Values {
    /// One string (`CDF_CHAR`).
    pub fn text(text: impl Into<String>) -> Values {
        Values {
            data_type: DataType::Char,
            data: Data::Text(vec![text.into()]),
        }
    }

    /// Doubles (`CDF_DOUBLE`).
    pub fn real8(values: Vec<f64>) -> Values {
        Values {
            data_type: DataType::Real8,
            data: Data::Float(values),
        }
    }

    /// Integers of `data_type` (an integer type or TT2000).
    pub fn integers(data_type: DataType, values: Vec<i64>) -> Values {
        Values {
            data_type,
            data: Data::Integer(values),
        }
    }

    /// Elements per value: a string's length for characters, else 1.
    pub(super) fn num_elems(&self) -> usize {
        match &self.data {
            Data::Text(v) => v.iter().map(String::len).max().unwrap_or(0).max(1),
            _ => 1,
        }
    }
}

/// One zVariable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name.
    pub name: String,
    /// The sizes of each record's dimensions: `[]` a scalar, `[3]` a vector.
    pub dims: Vec<usize>,
    /// Whether each record holds its own value (false: one record for all, as labels).
    pub record_varying: bool,
    /// The records.
    pub values: Values,
    /// The pad value (the format's stand-in for a record never written), if any.
    pub pad: Option<Values>,
    /// Its variable-scoped attributes, in order.
    pub attributes: Vec<(String, Values)>,
}

impl Variable {
    /// Values in one record.
    pub fn values_per_record(&self) -> usize {
        self.dims.iter().product::<usize>().max(1)
    }

    /// How many records it holds.
    pub fn records(&self) -> usize {
        self.values.data.len() / self.values_per_record()
    }

    /// The attribute `name`, if it has it.
    pub fn attribute(&self, name: &str) -> Option<&Values> {
        self.attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }
}

/// A whole CDF: global attributes (each with its entries) and zVariables.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Cdf {
    /// Global attributes, each with one or more entries, in order.
    pub globals: Vec<(String, Vec<Values>)>,
    /// The zVariables, in order.
    pub variables: Vec<Variable>,
}

impl Cdf {
    /// The variable `name`, if there is one.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The entries of the global attribute `name`, if there is one.
    pub fn global(&self, name: &str) -> Option<&[Values]> {
        self.globals
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
}
