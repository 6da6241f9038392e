//! The field registry: every per-particle quantity is declared once, by the module that owns it,
//! with its name, element type, default, snapshot name, physical units and whether it goes to
//! checkpoints and (later) between MPI ranks. Storage stays structure-of-arrays (`Vec` per
//! field, read directly in the pair loops); everything that must touch *every* field — adding,
//! re-ordering and removing particles, snapshots, checkpoints — walks the declarations
//! (`FieldSet::columns`) instead of naming the fields one by one.
//!
//! A module declares its fields with `field_set!`; `Particles` is itself declared that way and
//! holds the modules' sets (optional ones as `Option<Set>`, present only when the module is on,
//! so a run without gravity neither stores nor re-orders gravity's arrays).

use crate::math::{Matrix, Vector};

/// Physical dimension in code units, as exponents of length, mass and time, plus `per_volume`:
/// a further factor length^(-D * per_volume), so that a density is "mass per volume" in any
/// dimension `D`. Snapshot conversion attributes are derived from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Units {
    pub length: i8,
    pub mass: i8,
    pub time: i8,
    pub per_volume: i8,
}

impl Units {
    const fn of(length: i8, mass: i8, time: i8, per_volume: i8) -> Self {
        Self {
            length,
            mass,
            time,
            per_volume,
        }
    }
    pub const NONE: Self = Self::of(0, 0, 0, 0);
    pub const LENGTH: Self = Self::of(1, 0, 0, 0);
    pub const MASS: Self = Self::of(0, 1, 0, 0);
    pub const TIME: Self = Self::of(0, 0, 1, 0);
    pub const INVERSE_TIME: Self = Self::of(0, 0, -1, 0);
    pub const INVERSE_TIME2: Self = Self::of(0, 0, -2, 0);
    pub const VELOCITY: Self = Self::of(1, 0, -1, 0);
    pub const ACCELERATION: Self = Self::of(1, 0, -2, 0);
    /// The time derivative of an acceleration.
    pub const JERK: Self = Self::of(1, 0, -3, 0);
    /// Specific energy, also the gravitational potential: velocity squared.
    pub const SPECIFIC_ENERGY: Self = Self::of(2, 0, -2, 0);
    pub const SPECIFIC_ENERGY_RATE: Self = Self::of(2, 0, -3, 0);
    pub const MOMENTUM: Self = Self::of(1, 1, -1, 0);
    /// Mass times length (a mass moment).
    pub const MASS_MOMENT: Self = Self::of(1, 1, 0, 0);
    pub const ENERGY: Self = Self::of(2, 1, -2, 0);
    pub const ANGULAR_MOMENTUM: Self = Self::of(2, 1, -1, 0);
    pub const MASS_RATE: Self = Self::of(0, 1, -1, 0);
    pub const DENSITY: Self = Self::of(0, 1, 0, 1);
    /// Pressure: energy per volume.
    pub const PRESSURE: Self = Self::of(2, 1, -2, 1);

    /// The exponent of length in `D` dimensions.
    pub fn length_exponent(&self, dimension: usize) -> i32 {
        self.length as i32 - dimension as i32 * self.per_volume as i32
    }
}

/// The declaration of one field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldSpec {
    /// The field's name in the code and in checkpoints.
    pub name: &'static str,
    /// What it is (the doc comment of its declaration).
    pub description: &'static str,
    /// Dataset name in snapshots (`None`: not written to snapshots).
    pub snapshot: Option<&'static str>,
    pub units: Units,
    /// Written to checkpoints (everything a bit-exact restart needs).
    pub checkpoint: bool,
    /// Sent with a particle that moves to another rank (domain decomposition).
    pub exchange: bool,
    /// Meaningful for gas only: not written for collisionless bodies.
    pub gas_only: bool,
}

impl FieldSpec {
    /// A field that goes to checkpoints and moves with its particle, not to snapshots.
    pub const fn named(name: &'static str, description: &'static str) -> Self {
        Self {
            name,
            description,
            snapshot: None,
            units: Units::NONE,
            checkpoint: true,
            exchange: true,
            gas_only: false,
        }
    }
    /// Written to snapshots as `dataset`.
    pub const fn snapshot(mut self, dataset: &'static str) -> Self {
        self.snapshot = Some(dataset);
        self
    }
    pub const fn units(mut self, units: Units) -> Self {
        self.units = units;
        self
    }
    /// A gas property (density, internal energy, ...): bodies' snapshots leave it out.
    pub const fn gas(mut self) -> Self {
        self.gas_only = true;
        self
    }
    /// Recomputed from the others on the receiving rank: not exchanged (still checkpointed,
    /// since a restart must not recompute what the uninterrupted run carried over).
    pub const fn local(mut self) -> Self {
        self.exchange = false;
        self
    }
}

/// A read-only view of one field's storage.
#[derive(Clone, Copy, Debug)]
pub enum Column<'a, const D: usize> {
    F64(&'a [f64]),
    U64(&'a [u64]),
    U8(&'a [u8]),
    Bool(&'a [bool]),
    Vector(&'a [Vector<D>]),
    /// A D x D tensor per particle (gradients, the meshless schemes' matrices). Checkpointed
    /// like any field; snapshots leave matrix fields out.
    Matrix(&'a [Matrix<D>]),
}

/// A mutable view of one field's storage.
#[derive(Debug)]
pub enum ColumnMut<'a, const D: usize> {
    F64(&'a mut Vec<f64>),
    U64(&'a mut Vec<u64>),
    U8(&'a mut Vec<u8>),
    Bool(&'a mut Vec<bool>),
    Vector(&'a mut Vec<Vector<D>>),
    Matrix(&'a mut Vec<Matrix<D>>),
}

/// The element types a field may have.
pub trait Element<const D: usize>: Copy + Send + Sync + 'static {
    fn column(v: &[Self]) -> Column<'_, D>;
    fn column_mut(v: &mut Vec<Self>) -> ColumnMut<'_, D>;
}

macro_rules! element {
    ($t:ty, $variant:ident) => {
        impl<const D: usize> Element<D> for $t {
            fn column(v: &[Self]) -> Column<'_, D> {
                Column::$variant(v)
            }
            fn column_mut(v: &mut Vec<Self>) -> ColumnMut<'_, D> {
                ColumnMut::$variant(v)
            }
        }
    };
}
element!(f64, F64);
element!(u64, U64);
element!(u8, U8);
element!(bool, Bool);

impl<const D: usize> Element<D> for Vector<D> {
    fn column(v: &[Self]) -> Column<'_, D> {
        Column::Vector(v)
    }
    fn column_mut(v: &mut Vec<Self>) -> ColumnMut<'_, D> {
        ColumnMut::Vector(v)
    }
}

impl<const D: usize> Element<D> for Matrix<D> {
    fn column(v: &[Self]) -> Column<'_, D> {
        Column::Matrix(v)
    }
    fn column_mut(v: &mut Vec<Self>) -> ColumnMut<'_, D> {
        ColumnMut::Matrix(v)
    }
}

impl<const D: usize> Column<'_, D> {
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::U64(v) => v.len(),
            Column::U8(v) => v.len(),
            Column::Bool(v) => v.len(),
            Column::Vector(v) => v.len(),
            Column::Matrix(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Applies a generic operation to whichever element type a mutable column holds.
macro_rules! on_column {
    ($col:expr, $v:ident => $body:expr) => {
        match $col {
            ColumnMut::F64($v) => $body,
            ColumnMut::U64($v) => $body,
            ColumnMut::U8($v) => $body,
            ColumnMut::Bool($v) => $body,
            ColumnMut::Vector($v) => $body,
            ColumnMut::Matrix($v) => $body,
        }
    };
}

impl<const D: usize> ColumnMut<'_, D> {
    pub fn len(&self) -> usize {
        on_column!(self, v => v.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Slot `k` takes old slot `perm[k]`.
    pub fn permute(self, perm: &[usize]) {
        fn apply<T: Copy + Send + Sync>(v: &mut Vec<T>, perm: &[usize]) {
            use rayon::prelude::*;
            let new: Vec<T> = perm
                .par_iter()
                .with_min_len(crate::parallel::CHEAP_ITEMS)
                .map(|&k| v[k])
                .collect();
            *v = new;
        }
        on_column!(self, v => apply(v, perm))
    }

    /// Removes slot `i`, moving the last slot into it.
    pub fn swap_remove(self, i: usize) {
        on_column!(self, v => { v.swap_remove(i); })
    }

    pub fn truncate(self, n: usize) {
        on_column!(self, v => v.truncate(n))
    }

    pub fn reserve(self, n: usize) {
        on_column!(self, v => v.reserve(n))
    }
}

/// A group of per-particle fields declared with `field_set!`.
pub trait FieldSet<const D: usize> {
    /// Calls `f` with every field's declaration and storage, in declaration order.
    fn columns(&self, f: &mut dyn FnMut(&'static FieldSpec, Column<'_, D>));
    /// As `columns`, mutably.
    fn columns_mut(&mut self, f: &mut dyn FnMut(&'static FieldSpec, ColumnMut<'_, D>));
    /// Appends one particle with every field at its declared default.
    fn push_default(&mut self);
    /// Sets the particle count to `n`, new particles at the declared defaults.
    fn resize(&mut self, n: usize);
    /// Particles held (the length of the first field; every field has the same length).
    fn len(&self) -> usize;
    /// A set of `n` particles with every field at its default.
    fn with_len(n: usize) -> Self
    where
        Self: Sized + Default,
    {
        let mut s = Self::default();
        for _ in 0..n {
            s.push_default();
        }
        s
    }

    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Re-orders every field: slot `k` takes old slot `perm[k]`.
    fn permute(&mut self, perm: &[usize]) {
        assert_eq!(
            perm.len(),
            self.len(),
            "permutation length must match particle count"
        );
        self.columns_mut(&mut |_, c| c.permute(perm));
    }

    /// Removes particle `i` (its slot takes the last particle).
    fn swap_remove(&mut self, i: usize) {
        self.columns_mut(&mut |_, c| c.swap_remove(i));
    }

    /// Keeps the first `n` particles.
    fn truncate(&mut self, n: usize) {
        self.columns_mut(&mut |_, c| c.truncate(n));
    }

    /// The declarations, in order.
    fn specs(&self) -> Vec<&'static FieldSpec> {
        let mut out = Vec::new();
        self.columns(&mut |s, _| out.push(s));
        out
    }
}

/// An optional module's fields: present only while the module is on.
impl<const D: usize, T: FieldSet<D>> FieldSet<D> for Option<T> {
    fn columns(&self, f: &mut dyn FnMut(&'static FieldSpec, Column<'_, D>)) {
        if let Some(s) = self {
            s.columns(f);
        }
    }
    fn columns_mut(&mut self, f: &mut dyn FnMut(&'static FieldSpec, ColumnMut<'_, D>)) {
        if let Some(s) = self {
            s.columns_mut(f);
        }
    }
    fn push_default(&mut self) {
        if let Some(s) = self {
            s.push_default();
        }
    }
    fn resize(&mut self, n: usize) {
        if let Some(s) = self {
            s.resize(n);
        }
    }
    fn len(&self) -> usize {
        self.as_ref().map_or(0, T::len)
    }
}

/// Declares a structure-of-arrays field set: a struct with one `pub Vec<T>` per field and its
/// `FieldSet` implementation. Each field is written as
///
/// ```text
/// /// What it is (becomes the field's description).
/// name: Type = default => option(args), option(args);
/// ```
///
/// with the options of `FieldSpec` (`snapshot("Density")`, `units(Units::DENSITY)`,
/// `local()`); `=> ;` with no options declares a checkpointed, exchanged field. A trailing
/// `sets { name: Type, ... }` embeds other field sets (e.g. `Option<GravityFields>`), whose
/// fields then belong to this set's particles. The struct may take `<const D: usize>` (the
/// name must be `D`) when a field is a `Vector<D>`.
#[macro_export]
macro_rules! field_set {
    // The struct is generic over the dimension.
    (@impl $name:ident [$d:ident] $fields:tt $sets:tt) => {
        impl<const D: usize> $crate::particles::field::FieldSet<D> for $name<D> {
            $crate::field_set!(@body $fields $sets);
        }
    };
    // The struct serves every dimension.
    (@impl $name:ident [] $fields:tt $sets:tt) => {
        impl<const D: usize> $crate::particles::field::FieldSet<D> for $name {
            $crate::field_set!(@body $fields $sets);
        }
    };
    (@body {$($field:ident : $ty:ty = $default:expr;)*} {$($set:ident)*}) => {
        fn columns(
            &self,
            f: &mut dyn FnMut(
                &'static $crate::particles::field::FieldSpec,
                $crate::particles::field::Column<'_, D>,
            ),
        ) {
            let specs = Self::own_specs();
            let mut _k = 0;
            $(
                f(
                    &specs[_k],
                    <$ty as $crate::particles::field::Element<D>>::column(&self.$field),
                );
                _k += 1;
            )*
            $( $crate::particles::field::FieldSet::<D>::columns(&self.$set, f); )*
        }

        fn columns_mut(
            &mut self,
            f: &mut dyn FnMut(
                &'static $crate::particles::field::FieldSpec,
                $crate::particles::field::ColumnMut<'_, D>,
            ),
        ) {
            let specs = Self::own_specs();
            let mut _k = 0;
            $(
                f(
                    &specs[_k],
                    <$ty as $crate::particles::field::Element<D>>::column_mut(&mut self.$field),
                );
                _k += 1;
            )*
            $( $crate::particles::field::FieldSet::<D>::columns_mut(&mut self.$set, f); )*
        }

        fn push_default(&mut self) {
            $( self.$field.push($default); )*
            $( $crate::particles::field::FieldSet::<D>::push_default(&mut self.$set); )*
        }

        fn resize(&mut self, n: usize) {
            $( self.$field.resize(n, $default); )*
            $( $crate::particles::field::FieldSet::<D>::resize(&mut self.$set, n); )*
        }

        fn len(&self) -> usize {
            $crate::field_set!(@len self $($field)*)
        }
    };
    (@len $self:ident $first:ident $($rest:ident)*) => { $self.$first.len() };
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident $(<const $d:ident: usize>)? {
            $(
                $(#[doc = $doc:literal])*
                $field:ident : $ty:ty = $default:expr => $($opt:ident ( $($arg:expr),* )),* ;
            )*
        }
        $(sets {
            $( $(#[doc = $sdoc:literal])* $set:ident : $sty:ty ),* $(,)?
        })?
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, Default)]
        $vis struct $name $(<const $d: usize>)? {
            $(
                $(#[doc = $doc])*
                pub $field: Vec<$ty>,
            )*
            $($(
                $(#[doc = $sdoc])*
                pub $set: $sty,
            )*)?
        }

        impl $(<const $d: usize>)? $name $(<$d>)? {
            /// The declarations of this struct's own fields (not of its embedded sets).
            pub fn own_specs() -> &'static [$crate::particles::field::FieldSpec] {
                const SPECS: &[$crate::particles::field::FieldSpec] = &[$(
                    $crate::particles::field::FieldSpec::named(
                        stringify!($field),
                        concat!($($doc),*),
                    ) $(.$opt($($arg),*))*
                ),*];
                SPECS
            }
        }

        $crate::field_set!(@impl $name [$($d)?] {$($field: $ty = $default;)*} {$($($set)*)?});
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::field_set! {
        /// A test set generic over the dimension.
        struct Outer<const D: usize> {
            /// An identifier.
            id: u64 = 7 => snapshot("ParticleIDs");
            /// A position.
            x: Vector<D> = Vector::zero() => units(Units::LENGTH), local();
        }
        sets {
            inner: Option<Inner>,
        }
    }

    crate::field_set! {
        /// A test set for every dimension.
        struct Inner {
            /// A density.
            rho: f64 = 1.5 => snapshot("Density"), units(Units::DENSITY);
            /// A flag.
            flag: bool = true => ;
        }
    }

    #[test]
    fn declarations_drive_storage_and_specs() {
        let mut s = Outer::<2>::with_len(3);
        assert!(s.inner.is_none());
        assert_eq!(FieldSet::<2>::specs(&s).len(), 2);
        s.inner = Some(<Inner as FieldSet<2>>::with_len(3));
        s.id = vec![10, 11, 12];
        s.inner.as_mut().unwrap().rho = vec![0.5, 1.5, 2.5];
        let specs = FieldSet::<2>::specs(&s);
        let names: Vec<_> = specs.iter().map(|s| s.name).collect();
        assert_eq!(names, ["id", "x", "rho", "flag"]);
        assert_eq!(specs[0].description, " An identifier.");
        assert_eq!(specs[0].snapshot, Some("ParticleIDs"));
        assert!(specs[1].checkpoint && !specs[1].exchange);
        assert_eq!(specs[2].units.length_exponent(2), -2);

        s.permute(&[2, 0, 1]);
        assert_eq!(s.id, [12, 10, 11]);
        assert_eq!(s.inner.as_ref().unwrap().rho, [2.5, 0.5, 1.5]);
        s.swap_remove(0);
        assert_eq!(s.id, [11, 10]);
        assert_eq!(s.inner.as_ref().unwrap().rho, [1.5, 0.5]);
        s.push_default();
        assert_eq!(s.id, [11, 10, 7]);
        assert_eq!(s.inner.as_ref().unwrap().flag, [true, true, true]);
        s.truncate(1);
        assert_eq!(FieldSet::<2>::len(&s), 1);
        let mut lens = Vec::new();
        s.columns(&mut |_, c| lens.push(c.len()));
        assert_eq!(lens, [1, 1, 1, 1]);
    }
}
