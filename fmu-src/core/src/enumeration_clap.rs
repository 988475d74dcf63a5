//! `clap::ValueEnum` for the [`crate::enumeration!`] types, with the `clap` feature (the
//! harness CLI); without it, nothing. Kept apart from `enumeration.rs` because the build
//! script compiles that file (through `policy/format.rs`) without clap.

/// `clap::ValueEnum` for an [`enumeration!`] type (feature `clap`).
#[cfg(feature = "clap")]
#[doc(hidden)]
#[macro_export]
macro_rules! __enumeration_clap {
    ($T:ident; $( $V:ident )+) => {
        impl ::clap::ValueEnum for $T {
            fn value_variants<'a>() -> &'a [Self] {
                &[$( $T::$V, )+]
            }
            fn to_possible_value(&self) -> Option<::clap::builder::PossibleValue> {
                let v = $crate::enumeration::Enumeration::variant(*self);
                Some(::clap::builder::PossibleValue::new(v.name).help(v.description))
            }
        }
    };
}

#[cfg(not(feature = "clap"))]
#[doc(hidden)]
#[macro_export]
macro_rules! __enumeration_clap {
    ($T:ident; $( $V:ident )+) => {};
}
