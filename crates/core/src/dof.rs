//! The joint counts an arm sized at run time may have (a URDF's), in one list: [`MAX_DOF`],
//! [`with_dof!`](crate::with_dof) (a run-time count to a compile-time `N`) and the variants of
//! [`crate::dynamic::DynArm`] are all generated from it, so a size is added in one place (a
//! test checks that every count from 1 to `MAX_DOF` dispatches).

/// Calls `$crate::$callback!` with `[$($args)*]` followed by every supported joint count and
/// the name of its [`crate::dynamic::DynArm`] variant: the one list of sizes.
#[doc(hidden)]
#[macro_export]
macro_rules! __dofs {
    ($callback:ident ! [$($args:tt)*]) => {
        $crate::$callback! { [$($args)*]
            (1 C1) (2 C2) (3 C3) (4 C4) (5 C5) (6 C6) (7 C7) (8 C8) (9 C9) (10 C10)
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __last_dof {
    ([] $(($d:literal $v:ident))*) => {{
        let all = [$($d),*];
        all[all.len() - 1]
    }};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __with_dof_arms {
    ([$n:expr, $N:ident, $body:expr, $otherwise:expr] $(($d:literal $v:ident))*) => {
        match $n {
            $(
                $d => {
                    const $N: usize = $d;
                    $body
                }
            )*
            _ => $otherwise,
        }
    };
}

/// The largest joint count an arm sized at run time may have (the last of the list).
pub const MAX_DOF: usize = crate::__dofs!(__last_dof![]);

/// Runs `$body` with `$n` (a run-time joint count, 1 to [`MAX_DOF`]) bound as the const `$N`;
/// evaluates `$otherwise` for any other count.
///
/// ```
/// fn zeros(n: usize) -> Option<f64> {
///     usde_core::with_dof!(n, N => Some(usde_core::Vector::<N>::zeros().sum()), None)
/// }
/// assert_eq!(zeros(7), Some(0.0));
/// assert_eq!(zeros(usde_core::dof::MAX_DOF + 1), None);
/// ```
#[macro_export]
macro_rules! with_dof {
    ($n:expr, $N:ident => $body:expr, $otherwise:expr) => {
        $crate::__dofs!(__with_dof_arms![$n, $N, $body, $otherwise])
    };
}

#[cfg(test)]
mod tests {
    use super::MAX_DOF;

    /// Every count from 1 to MAX_DOF dispatches to itself, and nothing else does: a size missing
    /// from the list (or MAX_DOF raised without it) fails here.
    #[test]
    fn every_count_up_to_max_dof_dispatches() {
        for n in 0..=MAX_DOF + 2 {
            let got = with_dof!(n, N => Some(N), None);
            let expected = (1..=MAX_DOF).contains(&n).then_some(n);
            assert_eq!(got, expected, "joint count {n}");
        }
    }
}
