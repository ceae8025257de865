//! [`variables!`]: the one way a model declares its variable table.

/// Declares a model's variable table: `Vr`, the value references as an enum in
/// table order, and `VARIABLES`, the table, whose entry `i` has `vr == i` by
/// construction, so the table and the names the code uses cannot drift apart.
/// `Vr::X as u32` is a compile-time constant. The table is a slice of a promoted
/// constant, which the compiler addresses directly (a `pub static` array is reached
/// through the GOT in a cdylib).
///
/// Each row is `Id => "name", Causality, Variability, kind, "description";`.
///
/// ```
/// use fmu_export::Kind;
///
/// fmu_export::variables! {
///     Gain => "k", Parameter, Fixed, Kind::real(2.0, None, Some(0.0)), "Gain";
///     In => "u", Input, Continuous, Kind::real(0.0, Some("V"), None), "Input";
///     Out => "y", Output, Continuous, Kind::real(0.0, Some("V"), None), "k u";
/// }
///
/// assert_eq!(Vr::Out as u32, 2);
/// assert_eq!(VARIABLES[Vr::In as usize].name, "u");
/// assert_eq!(VARIABLES.len(), 3);
/// ```
#[macro_export]
macro_rules! variables {
    ($( $id:ident => $name:literal, $caus:ident, $var:ident, $kind:expr, $desc:literal; )*) => {
        /// Value references, in table order.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(u32)]
        pub enum Vr { $($id),* }

        /// The variable table; `VARIABLES[i].vr == i`.
        pub static VARIABLES: &[$crate::Var] = &[ $( $crate::Var {
            name: $name,
            vr: Vr::$id as u32,
            causality: $crate::Causality::$caus,
            variability: $crate::Variability::$var,
            kind: $kind,
            description: $desc,
        } ),* ];
    };
}
