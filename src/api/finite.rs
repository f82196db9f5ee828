//! The guard on the serialisation path: a result holding a non-finite number (which
//! serde_json would write as `null` where the schema says number) is never sent. [`check`]
//! walks any `Serialize` value with a serializer that writes nothing and stops at the first
//! NaN or infinity, giving its JSON path; the routes answer 422 instead of the result.

use std::borrow::Cow;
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

/// A step of the path. Struct fields (all but map keys) are `&'static str`: no allocation
/// per field walked.
enum Seg {
    Key(Cow<'static, str>),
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
        self.path.push(Seg::Key(Cow::Borrowed(variant)));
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
        self.element(Seg::Key(Cow::Owned(k)), v)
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
        self.element(Seg::Key(Cow::Borrowed(key)), v)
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
        self.element(Seg::Key(Cow::Borrowed(key)), v)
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

/// Why [`to_json`] gave no JSON.
#[derive(Debug)]
pub enum ToJsonError {
    /// A non-finite number, with its path (from [`check`]).
    NonFinite(NonFinite),
    /// serde_json failed (a custom error of a `Serialize` impl).
    Json(serde_json::Error),
}

/// The compact JSON of `value`, written into a buffer of `capacity` bytes, or the first
/// non-finite number in it. One pass: the numbers are checked as they are written (by
/// [`Guard`]); only when one is not finite is the value walked again by [`check`] for the
/// path. The same answer as [`check`] followed by `serde_json::to_vec`, at the cost of one
/// serialisation.
pub fn to_json<T: Serialize + ?Sized>(value: &T, capacity: usize) -> Result<Vec<u8>, ToJsonError> {
    let mut out = Vec::with_capacity(capacity);
    let mut ser = serde_json::Serializer::new(ShortWrites(&mut out));
    match value.serialize(Guard(&mut ser)) {
        Ok(()) => Ok(out),
        Err(e) if e.to_string().starts_with(NON_FINITE) => match check(value) {
            Err(n) => Err(ToJsonError::NonFinite(n)),
            // Not reached: the guard and the walk see the same numbers.
            Ok(()) => Err(ToJsonError::Json(e)),
        },
        Err(e) => Err(ToJsonError::Json(e)),
    }
}

/// The writer of [`to_json`]: the bytes appended to the vector as `Vec`'s own writer does,
/// but a piece of up to [`SHORT_WRITE`] bytes is pushed byte by byte instead of through
/// `memcpy`. serde_json writes a result in thousands of such pieces (`,`, `:`, quotes, keys,
/// numbers); the static musl build's `memcpy` (`rep movsq`) costs far more per call than
/// glibc's for them (docs/PERFORMANCE.md, "HTTP throughput").
struct ShortWrites<'a>(&'a mut Vec<u8>);

/// Longest piece [`ShortWrites`] pushes byte by byte, bytes.
const SHORT_WRITE: usize = 16;

impl std::io::Write for ShortWrites<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.write_all(buf)?;
        Ok(buf.len())
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        if buf.len() <= SHORT_WRITE {
            self.0.reserve(buf.len());
            for &b in buf {
                self.0.push(b);
            }
        } else {
            self.0.extend_from_slice(buf);
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The message of the guard's error (never sent: [`to_json`] turns it into the path).
const NON_FINITE: &str = "roadlux: non-finite number";

/// A serializer that forwards to `S` and fails at the first NaN or infinity, which serde_json
/// would write as `null`.
struct Guard<S>(S);

/// A value serialised through [`Guard`].
struct Guarded<'a, T: ?Sized>(&'a T);

impl<T: Serialize + ?Sized> Serialize for Guarded<'_, T> {
    fn serialize<S: ser::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(Guard(s))
    }
}

fn finite_or<E: ser::Error>(v: f64) -> Result<(), E> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(E::custom(NON_FINITE))
    }
}

macro_rules! forward {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, v: $t) -> Result<S::Ok, S::Error> { self.0.$name(v) })*
    };
}

impl<S: ser::Serializer> ser::Serializer for Guard<S> {
    type Ok = S::Ok;
    type Error = S::Error;
    type SerializeSeq = Guard<S::SerializeSeq>;
    type SerializeTuple = Guard<S::SerializeTuple>;
    type SerializeTupleStruct = Guard<S::SerializeTupleStruct>;
    type SerializeTupleVariant = Guard<S::SerializeTupleVariant>;
    type SerializeMap = Guard<S::SerializeMap>;
    type SerializeStruct = Guard<S::SerializeStruct>;
    type SerializeStructVariant = Guard<S::SerializeStructVariant>;

    forward!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_u128: u128, serialize_char: char,
        serialize_str: &str, serialize_bytes: &[u8], serialize_unit_struct: &'static str);

    fn serialize_f32(self, v: f32) -> Result<S::Ok, S::Error> {
        finite_or(f64::from(v))?;
        self.0.serialize_f32(v)
    }
    fn serialize_f64(self, v: f64) -> Result<S::Ok, S::Error> {
        finite_or(v)?;
        self.0.serialize_f64(v)
    }
    fn serialize_none(self) -> Result<S::Ok, S::Error> {
        self.0.serialize_none()
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<S::Ok, S::Error> {
        self.0.serialize_some(&Guarded(v))
    }
    fn serialize_unit(self) -> Result<S::Ok, S::Error> {
        self.0.serialize_unit()
    }
    fn serialize_unit_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
    ) -> Result<S::Ok, S::Error> {
        self.0.serialize_unit_variant(name, index, variant)
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        v: &T,
    ) -> Result<S::Ok, S::Error> {
        self.0.serialize_newtype_struct(name, &Guarded(v))
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<S::Ok, S::Error> {
        self.0
            .serialize_newtype_variant(name, index, variant, &Guarded(v))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Self::SerializeSeq, S::Error> {
        self.0.serialize_seq(len).map(Guard)
    }
    fn serialize_tuple(self, len: usize) -> Result<Self::SerializeTuple, S::Error> {
        self.0.serialize_tuple(len).map(Guard)
    }
    fn serialize_tuple_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> Result<Self::SerializeTupleStruct, S::Error> {
        self.0.serialize_tuple_struct(name, len).map(Guard)
    }
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Self::SerializeTupleVariant, S::Error> {
        self.0
            .serialize_tuple_variant(name, index, variant, len)
            .map(Guard)
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Self::SerializeMap, S::Error> {
        self.0.serialize_map(len).map(Guard)
    }
    fn serialize_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> Result<Self::SerializeStruct, S::Error> {
        self.0.serialize_struct(name, len).map(Guard)
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        index: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Self::SerializeStructVariant, S::Error> {
        self.0
            .serialize_struct_variant(name, index, variant, len)
            .map(Guard)
    }
    fn is_human_readable(&self) -> bool {
        self.0.is_human_readable()
    }
}

/// The compound serializers: each element or field goes through the guard; `end` as is.
macro_rules! guard_compound {
    ($trait:ident, $method:ident) => {
        impl<C: ser::$trait> ser::$trait for Guard<C> {
            type Ok = C::Ok;
            type Error = C::Error;
            fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), C::Error> {
                self.0.$method(&Guarded(v))
            }
            fn end(self) -> Result<C::Ok, C::Error> {
                self.0.end()
            }
        }
    };
    ($trait:ident, $method:ident, keyed) => {
        impl<C: ser::$trait> ser::$trait for Guard<C> {
            type Ok = C::Ok;
            type Error = C::Error;
            fn $method<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                v: &T,
            ) -> Result<(), C::Error> {
                self.0.$method(key, &Guarded(v))
            }
            fn skip_field(&mut self, key: &'static str) -> Result<(), C::Error> {
                self.0.skip_field(key)
            }
            fn end(self) -> Result<C::Ok, C::Error> {
                self.0.end()
            }
        }
    };
}

guard_compound!(SerializeSeq, serialize_element);
guard_compound!(SerializeTuple, serialize_element);
guard_compound!(SerializeTupleStruct, serialize_field);
guard_compound!(SerializeTupleVariant, serialize_field);
guard_compound!(SerializeStruct, serialize_field, keyed);
guard_compound!(SerializeStructVariant, serialize_field, keyed);

impl<C: ser::SerializeMap> ser::SerializeMap for Guard<C> {
    type Ok = C::Ok;
    type Error = C::Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), C::Error> {
        self.0.serialize_key(&Guarded(k))
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), C::Error> {
        self.0.serialize_value(&Guarded(v))
    }
    fn end(self) -> Result<C::Ok, C::Error> {
        self.0.end()
    }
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
    fn short_writes_append_what_vec_appends() {
        use std::io::Write as _;
        let (mut want, mut got) = (Vec::new(), Vec::new());
        for n in 0..=3 * SHORT_WRITE {
            let piece: Vec<u8> = (0..n as u8).map(|b| b.wrapping_mul(37)).collect();
            want.write_all(&piece).unwrap();
            ShortWrites(&mut got).write_all(&piece).unwrap();
            assert_eq!(ShortWrites(&mut got).write(&piece).unwrap(), n);
            want.extend_from_slice(&piece);
        }
        assert_eq!(got, want);
        // Long and short keys, strings and numbers, around the byte-by-byte limit.
        let v = serde_json::json!({
            "k": "a", "a_key_of_sixteen": "a string longer than sixteen bytes",
            "numbers": [0.1, 1.0e-300, 123456789.123, -2.5e21], "n\u{e9}": "\"esc\"\n"
        });
        assert_eq!(to_json(&v, 0).unwrap(), serde_json::to_vec(&v).unwrap());
    }

    #[test]
    fn to_json_writes_what_serde_json_writes() {
        let r = Result_ {
            areas: vec![ok_area(), ok_area()],
            by_name: BTreeMap::from([("a".into(), 1.5), ("b".into(), -0.25)]),
        };
        let want = serde_json::to_vec(&r).unwrap();
        assert_eq!(to_json(&r, 0).unwrap(), want);
        let v = serde_json::json!({"a": [1.0, 2.5, null, "x"], "b": {"c": true}});
        assert_eq!(to_json(&v, 16).unwrap(), serde_json::to_vec(&v).unwrap());
    }

    #[test]
    fn to_json_refuses_a_non_finite_number_with_its_path() {
        let mut bad = ok_area();
        bad.grid = vec![vec![1.0], vec![2.0, f64::NEG_INFINITY]];
        let r = Result_ {
            areas: vec![ok_area(), bad],
            by_name: BTreeMap::new(),
        };
        match to_json(&r, 0) {
            Err(ToJsonError::NonFinite(n)) => {
                assert_eq!(
                    (n.path.as_str(), n.value),
                    ("areas[1].grid[1][1]", f64::NEG_INFINITY)
                )
            }
            other => panic!("{other:?}"),
        }
        let r = Result_ {
            areas: vec![],
            by_name: BTreeMap::from([("lav".into(), f32::NAN)]),
        };
        assert!(
            matches!(to_json(&r, 0), Err(ToJsonError::NonFinite(n)) if n.path == "by_name.lav")
        );
        assert!(matches!(
            to_json(&Some(f64::NAN), 0),
            Err(ToJsonError::NonFinite(_))
        ));
    }

    #[test]
    fn serde_json_value_numbers_are_checked_too() {
        // serde_json::Value cannot hold NaN, so a Value passes; the guard is for typed results.
        let v = serde_json::json!({"a": [1.0, 2.5]});
        assert_eq!(check(&v), Ok(()));
    }
}
