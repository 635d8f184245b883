//! `string_enum!`: an enum whose variants each have one stable string, the form in which they
//! appear in JSON and in JS (warning codes, the solver's termination, …). The strings are the
//! public, serialised API; the enum is what Rust code matches on.

/// Defines the enum with `ALL` (every named variant, in declaration order), `as_str`,
/// `from_str_opt`, `Display`, serde as that string, and comparison with a `&str`
/// (`w.code == "ONE_POSE"`).
///
/// With a first line `other Name(String),` the enum also has that variant, which keeps any other
/// string as it was written (deserialising never fails, and writes it back unchanged); such an
/// enum is compared, hashed and ordered by its string, and has `From<&str>`. Without it the enum
/// is `Copy`, and an unknown string is an error that lists the known ones.
macro_rules! string_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $( $(#[$vmeta:meta])* $var:ident => $s:literal, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum $name {
            $( $(#[$vmeta])* $var, )+
        }

        impl $name {
            /// The string it has in JSON and in JS.
            pub fn as_str(&self) -> &'static str {
                match self {
                    $( $name::$var => $s, )+
                }
            }
        }

        $crate::string_enum::string_enum!(@common $name { $($var => $s,)+ });

        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(
                d: D,
            ) -> std::result::Result<$name, D::Error> {
                let s = <String as serde::Deserialize>::deserialize(d)?;
                $name::from_str_opt(&s).ok_or_else(|| {
                    serde::de::Error::custom(format!(
                        "unknown {} `{}`: expected one of {}",
                        stringify!($name),
                        s,
                        $name::names()
                    ))
                })
            }
        }
    };
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $(#[$ometa:meta])* other $other:ident(String),
            $( $(#[$vmeta:meta])* $var:ident => $s:literal, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone)]
        pub enum $name {
            $( $(#[$vmeta])* $var, )+
            $(#[$ometa])*
            $other(String),
        }

        // Equal, hashed and ordered by the string, so that an `Other` built by hand with a
        // named code's string is that code.
        impl PartialEq for $name {
            fn eq(&self, other: &$name) -> bool {
                self.as_str() == other.as_str()
            }
        }

        impl Eq for $name {}

        impl std::hash::Hash for $name {
            fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
                self.as_str().hash(h)
            }
        }

        impl PartialOrd for $name {
            fn partial_cmp(&self, other: &$name) -> Option<std::cmp::Ordering> {
                Some(self.cmp(other))
            }
        }

        impl Ord for $name {
            fn cmp(&self, other: &$name) -> std::cmp::Ordering {
                self.as_str().cmp(other.as_str())
            }
        }

        impl From<&str> for $name {
            /// The named variant of `s`, or `Other` holding it.
            fn from(s: &str) -> $name {
                $name::from_str_opt(s).unwrap_or_else(|| $name::$other(s.to_string()))
            }
        }

        impl $name {
            /// The string it has in JSON and in JS.
            pub fn as_str(&self) -> &str {
                match self {
                    $( $name::$var => $s, )+
                    $name::$other(s) => s,
                }
            }
        }

        $crate::string_enum::string_enum!(@common $name { $($var => $s,)+ });

        impl<'de> serde::Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(
                d: D,
            ) -> std::result::Result<$name, D::Error> {
                let s = <String as serde::Deserialize>::deserialize(d)?;
                Ok($name::from_str_opt(&s).unwrap_or($name::$other(s)))
            }
        }
    };
    (@common $name:ident { $( $var:ident => $s:literal, )+ }) => {
        impl $name {
            /// Every named variant, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$var),+];

            /// The named variants' strings, comma-separated (for messages that list them).
            pub fn names() -> String {
                $name::ALL.iter().map(|v| v.as_str()).collect::<Vec<_>>().join(", ")
            }

            /// The named variant of a string (as in JSON), if it is one.
            pub fn from_str_opt(s: &str) -> Option<$name> {
                match s {
                    $( $s => Some($name::$var), )+
                    _ => None,
                }
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                // (pad: width and alignment apply, as they did to the strings these were)
                f.pad(self.as_str())
            }
        }

        impl serde::Serialize for $name {
            fn serialize<S: serde::Serializer>(
                &self,
                s: S,
            ) -> std::result::Result<S::Ok, S::Error> {
                s.serialize_str(self.as_str())
            }
        }

        impl PartialEq<str> for $name {
            fn eq(&self, other: &str) -> bool {
                self.as_str() == other
            }
        }

        impl PartialEq<&str> for $name {
            fn eq(&self, other: &&str) -> bool {
                self.as_str() == *other
            }
        }
    };
}

pub(crate) use string_enum;

#[cfg(test)]
mod tests {
    use crate::calibration::{Heading, Stage, Termination};
    use crate::recording::WarningCode;

    #[test]
    fn each_variant_serialises_as_its_string_and_back() {
        for t in Termination::ALL {
            let json = serde_json::to_string(t).unwrap();
            assert_eq!(json, format!("\"{}\"", t.as_str()));
            assert_eq!(serde_json::from_str::<Termination>(&json).unwrap(), *t);
        }
        assert_eq!(Termination::ConvergedCost.to_string(), "converged (cost)");
        assert_eq!(Heading::Absolute, "absolute");
        assert_eq!(Stage::ALL.len(), 5);
        for c in WarningCode::ALL {
            let back: WarningCode = serde_json::from_value(serde_json::json!(c.as_str())).unwrap();
            assert_eq!(&back, c);
        }
        assert_eq!(WarningCode::OnePose.as_str(), "ONE_POSE");
    }

    #[test]
    fn an_unknown_string_is_an_error_listing_the_known_ones_or_is_kept() {
        let e = serde_json::from_str::<Heading>("\"north\"").unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown Heading `north`: expected one of absolute, local, relative"),
            "{e}"
        );
        // a warning code this library does not emit is kept, and written back unchanged
        let w: WarningCode = serde_json::from_str("\"IMPORTED\"").unwrap();
        assert_eq!(w, WarningCode::Other("IMPORTED".into()));
        assert_eq!(serde_json::to_string(&w).unwrap(), "\"IMPORTED\"");
        assert!(WarningCode::from_str_opt("IMPORTED").is_none());
        // an `Other` holding a named code's string is that code
        assert_eq!(WarningCode::Other("ONE_POSE".into()), WarningCode::OnePose);
        assert_eq!(WarningCode::from("ONE_POSE"), WarningCode::OnePose);
        assert!(matches!(
            WarningCode::from("ONE_POSE"),
            WarningCode::OnePose
        ));
        assert!(crate::calibration::TRUST_WARNINGS
            .contains(&WarningCode::Other("PRIOR_CONFLICT".into())));
    }

    #[test]
    fn display_pads_as_a_string_does() {
        assert_eq!(format!("[{:>5}]", WarningCode::Gap), "[  GAP]");
        assert_eq!(format!("[{:<8}]", Heading::Local), "[local   ]");
    }
}
