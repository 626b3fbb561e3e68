//! Modes: the small enums the scene file and the command line name by a word (`filter =
//! "trilinear"`, `--shading gooch`). Each is declared once with `modes!`, which gives it
//! one parser (case-insensitive, `_` and `-` alike, aliases allowed) whose error lists the valid
//! names, its canonical name for printing, and the lists of its values and names that help
//! texts and front ends use. The scene file and the CLI both parse through it, so a word
//! means the same thing everywhere.

use std::fmt;

/// A word that names no value of a mode.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModeError {
    /// What the word was meant to name ("filter", "wrap mode", …).
    pub what: &'static str,
    pub got: String,
    /// The canonical names of the mode's values.
    pub expected: &'static [&'static str],
}

impl fmt::Display for ModeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown {} '{}' (expected ", self.what, self.got)?;
        let n = self.expected.len();
        for (i, name) in self.expected.iter().enumerate() {
            let sep = match i {
                0 => "",
                _ if i + 1 == n => " or ",
                _ => ", ",
            };
            write!(f, "{sep}{name}")?;
        }
        f.write_str(")")
    }
}

impl std::error::Error for ModeError {}

/// Whether two words name the same thing: ASCII case ignored, `_` and `-` alike, surrounding
/// white space ignored.
pub fn same(word: &str, name: &str) -> bool {
    let fold = |c: u8| match c {
        b'_' => b'-',
        c => c.to_ascii_lowercase(),
    };
    let (a, b) = (word.trim().as_bytes(), name.as_bytes());
    a.len() == b.len() && a.iter().zip(b).all(|(&x, &y)| fold(x) == fold(y))
}

/// Declares a mode enum: each variant with its canonical name and any aliases,
/// `Variant = "name" | "alias" | …`. Derives `Clone, Copy, Debug, PartialEq, Eq, Hash`;
/// further attributes (`#[derive(Default)]` with a `#[default]` variant) pass through.
macro_rules! modes {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident ($what:literal) {
            $(
                $(#[$vmeta:meta])*
                $variant:ident = $canon:literal $(| $alias:literal)*
            ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        $vis enum $name {
            $(
                $(#[$vmeta])*
                $variant,
            )+
        }

        #[allow(dead_code)] // a private mode need not use every list
        impl $name {
            /// Every value, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];
            /// The canonical names, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($canon),+];
            /// Each value's aliases (accepted, not printed), in declaration order.
            pub const ALIASES: &'static [&'static [&'static str]] = &[$(&[$($alias),*]),+];
            /// What a value of this mode is called in messages.
            pub const WHAT: &'static str = $what;

            /// The canonical name.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $canon,)+
                }
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $name {
            type Err = $crate::mode::ModeError;
            fn from_str(s: &str) -> Result<Self, $crate::mode::ModeError> {
                $(
                    if $crate::mode::same(s, $canon) $(|| $crate::mode::same(s, $alias))* {
                        return Ok($name::$variant);
                    }
                )+
                Err($crate::mode::ModeError {
                    what: $what,
                    got: s.to_string(),
                    expected: Self::NAMES,
                })
            }
        }
    };
}

pub(crate) use modes;

#[cfg(test)]
mod tests {
    modes! {
        /// A test mode.
        #[derive(Default)]
        enum Fruit ("fruit") {
            #[default]
            Apple = "apple" | "pomme",
            BloodOrange = "blood-orange",
            Pear = "pear",
        }
    }

    #[test]
    fn names_aliases_and_errors() {
        assert_eq!("Pomme".parse::<Fruit>(), Ok(Fruit::Apple));
        assert_eq!("blood_orange".parse::<Fruit>(), Ok(Fruit::BloodOrange));
        assert_eq!(Fruit::BloodOrange.to_string(), "blood-orange");
        assert_eq!(Fruit::default(), Fruit::Apple);
        assert_eq!(Fruit::ALL.len(), Fruit::NAMES.len());
        for (f, name) in Fruit::ALL.iter().zip(Fruit::NAMES) {
            assert_eq!(name.parse::<Fruit>(), Ok(*f));
        }
        let e = "plum".parse::<Fruit>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown fruit 'plum' (expected apple, blood-orange or pear)"
        );
    }
}
