//! The guard on the serialisation path: a result holding a non-finite number (which
//! serde_json would write as `null` where the schema says number) is never sent. [`check`]
//! walks any `Serialize` value with a serializer that writes nothing and stops at the first
//! NaN or infinity, giving its JSON path; the routes answer 422 instead of the result.

use std::fmt;

use serde::Serialize;
use serde::ser;

/// A non-finite number at `path` (JSON path of the result, `areas[0].illuminance.eav`).
#[derive(Debug, Clone, PartialEq)]
pub struct NonFinite {
    pub path: String,
    pub value: f64,
}

impl fmt::Display for NonFinite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} would be {}", self.path, self.value)
    }
}

/// The error type of the walk: either the non-finite number found, or a custom error of a
/// `Serialize` impl (which then also fails in serde_json).
#[derive(Debug)]
pub enum WalkError {
    NonFinite(NonFinite),
    Custom(String),
}

impl fmt::Display for WalkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WalkError::NonFinite(n) => n.fmt(f),
            WalkError::Custom(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for WalkError {}

impl ser::Error for WalkError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        WalkError::Custom(msg.to_string())
    }
}

/// Ok when every number in `value` is finite; else the path and value of the first that is not.
pub fn check<T: Serialize + ?Sized>(value: &T) -> Result<(), NonFinite> {
    let mut path = Vec::new();
    match value.serialize(Walker { path: &mut path }) {
        Ok(()) | Err(WalkError::Custom(_)) => Ok(()),
        Err(WalkError::NonFinite(n)) => Err(n),
    }
}

enum Seg {
    Key(String),
    Index(usize),
}

fn render(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

struct Walker<'a> {
    path: &'a mut Vec<Seg>,
}

impl Walker<'_> {
    fn float(self, v: f64) -> Result<(), WalkError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(WalkError::NonFinite(NonFinite {
                path: render(self.path),
                value: v,
            }))
        }
    }
}

/// Walks a sequence, map or struct, keeping the path of the element being walked.
struct Compound<'a> {
    path: &'a mut Vec<Seg>,
    index: usize,
    key: Option<String>,
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, seg: Seg, v: &T) -> Result<(), WalkError> {
        self.path.push(seg);
        let r = v.serialize(Walker { path: self.path });
        self.path.pop();
        r
    }

    fn next_index<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        let i = self.index;
        self.index += 1;
        self.element(Seg::Index(i), v)
    }
}

macro_rules! ignore {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, _v: $t) -> Result<(), WalkError> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for Walker<'a> {
    type Ok = ();
    type Error = WalkError;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ignore!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_u128: u128, serialize_char: char,
        serialize_str: &str, serialize_bytes: &[u8], serialize_unit_struct: &'static str);

    fn serialize_f32(self, v: f32) -> Result<(), WalkError> {
        self.float(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), WalkError> {
        self.float(v)
    }
    fn serialize_none(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), WalkError> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), WalkError> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), WalkError> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), WalkError> {
        self.path.push(Seg::Key(variant.to_string()));
        let r = v.serialize(Walker { path: self.path });
        self.path.pop();
        r
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, WalkError> {
        Ok(Compound {
            path: self.path,
            index: 0,
            key: None,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<Compound<'a>, WalkError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, WalkError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, WalkError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, WalkError> {
        self.serialize_seq(None)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, WalkError> {
        self.serialize_seq(None)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, WalkError> {
        self.serialize_seq(None)
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        self.next_index(v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        self.next_index(v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        self.next_index(v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        self.next_index(v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), WalkError> {
        // Keys of the result's maps are strings (or numbers written as strings).
        self.key = Some(KeyText::of(k));
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), WalkError> {
        let k = self.key.take().unwrap_or_default();
        self.element(Seg::Key(k), v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), WalkError> {
        self.element(Seg::Key(key.to_string()), v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = WalkError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), WalkError> {
        self.element(Seg::Key(key.to_string()), v)
    }
    fn end(self) -> Result<(), WalkError> {
        Ok(())
    }
}

/// The text of a map key, through serde_json (a key that is not a string gives "?").
struct KeyText;

impl KeyText {
    fn of<T: Serialize + ?Sized>(k: &T) -> String {
        match serde_json::to_value(k) {
            Ok(serde_json::Value::String(s)) => s,
            Ok(v) => v.to_string(),
            Err(_) => "?".into(),
        }
    }
}

/// The 422 for a result that would hold a non-finite number. After the physical bounds of
/// validation only the luminaires' inputs scale a result (photometry intensities, flux factor,
/// maintenance factor, power), so the problem names them together with the result field.
pub fn problem(n: &NonFinite) -> super::error::ApiError {
    super::error::ApiError::invalid(
        "The result would not be a finite number",
        vec![super::error::FieldError::new(
            "rows",
            format!(
                "the result value {n}: the luminaires' photometry intensities, flux_factor, \
                 maintenance_factor or power_w are too large or too small for a finite result"
            ),
        )],
    )
    .kind("non-finite-result")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    struct Area {
        eav: f64,
        grid: Vec<Vec<f64>>,
        ti: Option<f64>,
    }

    #[derive(Serialize)]
    struct Result_ {
        areas: Vec<Area>,
        by_name: BTreeMap<String, f32>,
    }

    fn ok_area() -> Area {
        Area {
            eav: 1.0,
            grid: vec![vec![0.0, -0.0]],
            ti: None,
        }
    }

    #[test]
    fn finite_values_pass() {
        let r = Result_ {
            areas: vec![ok_area()],
            by_name: BTreeMap::from([("a".into(), 1.0)]),
        };
        assert_eq!(check(&r), Ok(()));
        assert_eq!(check(&f64::MAX), Ok(()));
        assert_eq!(check(&f64::MIN_POSITIVE), Ok(()));
    }

    #[test]
    fn serialising_a_non_finite_number_is_a_failure_with_its_path() {
        let mut bad = ok_area();
        bad.grid = vec![vec![1.0], vec![2.0, f64::NAN]];
        let r = Result_ {
            areas: vec![ok_area(), bad],
            by_name: BTreeMap::new(),
        };
        let e = check(&r).unwrap_err();
        assert_eq!(e.path, "areas[1].grid[1][1]");
        assert!(e.value.is_nan());

        let mut bad = ok_area();
        bad.ti = Some(f64::INFINITY);
        let e = check(&Result_ {
            areas: vec![bad],
            by_name: BTreeMap::new(),
        })
        .unwrap_err();
        assert_eq!((e.path.as_str(), e.value), ("areas[0].ti", f64::INFINITY));

        let r = Result_ {
            areas: vec![],
            by_name: BTreeMap::from([("lav".into(), f32::NEG_INFINITY)]),
        };
        assert_eq!(check(&r).unwrap_err().path, "by_name.lav");
    }

    #[test]
    fn serde_json_value_numbers_are_checked_too() {
        // serde_json::Value cannot hold NaN, so a Value passes; the guard is for typed results.
        let v = serde_json::json!({"a": [1.0, 2.5]});
        assert_eq!(check(&v), Ok(()));
    }
}
