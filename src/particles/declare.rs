//! The machinery of the particle store's one declaration (in
//! [`super`]): the [`Family`] a field belongs to, the set of families a
//! run has ([`Families`]), how a value becomes u64 words ([`Word`]) and the
//! `particle_fields!` macro that turns the list of fields into the struct
//! and everything that walks over all of them (select, append, the ghost
//! and record packing).

use crate::math::Vec3;

/// A group of fields that a scene needs as a whole or not at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Every scene: identity, phase space, mass, H, density, the block
    /// time line and the kick–drift–kick state.
    Core,
    /// The hydrodynamic force and energy equation.
    Hydro,
    /// Self-gravity.
    Gravity,
}

impl Family {
    fn bit(self) -> u8 {
        match self {
            Family::Core => 1,
            Family::Hydro => 2,
            Family::Gravity => 4,
        }
    }

    /// The name used in messages and checkpoints.
    pub fn name(self) -> &'static str {
        match self {
            Family::Core => "core",
            Family::Hydro => "hydro",
            Family::Gravity => "gravity",
        }
    }
}

/// The families a store holds: the fields of the others are empty `Vec`s.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Families(u8);

impl Families {
    /// Every family (what [`super::Particles::new`] and `default` hold).
    pub const ALL: Families = Families(1 | 2 | 4);

    /// The core fields only.
    pub const CORE: Families = Families(1);

    /// The families of a scene with or without hydrodynamics and
    /// self-gravity.
    pub fn of(hydro: bool, gravity: bool) -> Families {
        let mut f = Families::CORE;
        if hydro {
            f.0 |= Family::Hydro.bit();
        }
        if gravity {
            f.0 |= Family::Gravity.bit();
        }
        f
    }

    /// True when family `f` is held (the core always is).
    pub fn has(self, f: Family) -> bool {
        self.0 & f.bit() != 0
    }

    /// The bits, as a checkpoint stores them.
    pub fn bits(self) -> u8 {
        self.0
    }

    /// The families of stored bits; `None` for bits no family has or
    /// without the core.
    pub fn from_bits(b: u8) -> Option<Families> {
        (b & !Families::ALL.0 == 0 && b & 1 != 0).then_some(Families(b))
    }

    /// The held families' names, e.g. "core+hydro".
    pub fn names(self) -> String {
        let all = [Family::Core, Family::Hydro, Family::Gravity];
        let held: Vec<&str> = all
            .iter()
            .filter(|f| self.has(**f))
            .map(|f| f.name())
            .collect();
        held.join("+")
    }
}

impl Default for Families {
    fn default() -> Self {
        Families::ALL
    }
}

/// A field's element as u64 words, bit for bit (`f64::to_bits`).
pub trait Word: Copy {
    /// Words per element.
    const WORDS: usize;
    /// Appends the element's words.
    fn put(self, out: &mut Vec<u64>);
    /// The element of the words at the start of `r`.
    fn get(r: &[u64]) -> Self;
}

impl Word for u64 {
    const WORDS: usize = 1;
    fn put(self, out: &mut Vec<u64>) {
        out.push(self);
    }
    fn get(r: &[u64]) -> Self {
        r[0]
    }
}

impl Word for u32 {
    const WORDS: usize = 1;
    fn put(self, out: &mut Vec<u64>) {
        out.push(self as u64);
    }
    fn get(r: &[u64]) -> Self {
        r[0] as u32
    }
}

impl Word for u8 {
    const WORDS: usize = 1;
    fn put(self, out: &mut Vec<u64>) {
        out.push(self as u64);
    }
    fn get(r: &[u64]) -> Self {
        r[0] as u8
    }
}

impl Word for f64 {
    const WORDS: usize = 1;
    fn put(self, out: &mut Vec<u64>) {
        out.push(self.to_bits());
    }
    fn get(r: &[u64]) -> Self {
        f64::from_bits(r[0])
    }
}

impl Word for Vec3 {
    const WORDS: usize = 3;
    fn put(self, out: &mut Vec<u64>) {
        out.extend(self.map(f64::to_bits));
    }
    fn get(r: &[u64]) -> Self {
        [r[0], r[1], r[2]].map(f64::from_bits)
    }
}

/// What the declaration says of one field.
#[derive(Debug, Clone, Copy)]
pub struct FieldInfo {
    /// The field's name in [`super::Particles`].
    pub name: &'static str,
    /// Its family.
    pub family: Family,
    /// u64 words per element.
    pub words: usize,
    /// Bytes per element in memory.
    pub bytes: usize,
    /// It travels in ghosts.
    pub ghost: bool,
    /// It travels in migration and checkpoint records.
    pub record: bool,
}

/// Words per particle of the fields of `fields` that `families` hold and
/// that travel (`ghost`: in ghosts; otherwise in records).
pub const fn words(fields: &[FieldInfo], families: Families, ghost: bool) -> usize {
    let mut n = 0;
    let mut k = 0;
    while k < fields.len() {
        let f = &fields[k];
        let travels = if ghost { f.ghost } else { f.record };
        if travels && families.0 & f.family_bit() != 0 {
            n += f.words;
        }
        k += 1;
    }
    n
}

impl FieldInfo {
    const fn family_bit(&self) -> u8 {
        match self.family {
            Family::Core => 1,
            Family::Hydro => 2,
            Family::Gravity => 4,
        }
    }
}

/// Declares the particle store: each field once, as
/// `/// doc` `name: Type = default, Family, ghost = bool, record = bool;`
/// in record order. Generates the struct (one `pub Vec` per field and the
/// `families` it holds), `FIELDS`, `zeroed`, `with_families`, `select`,
/// `append`, the in-place `reorder`, `keep_range` and `replace_front`, and the
/// ghost and record packing.
macro_rules! particle_fields {
    ($(
        $(#[doc = $doc:expr])*
        $name:ident : $ty:ty = $default:expr, $family:ident,
            ghost = $ghost:literal, record = $record:literal;
    )*) => {
        /// All particles of this rank: one `Vec` per field; the fields of
        /// a family the store does not hold are empty.
        #[derive(Debug, Clone, PartialEq)]
        pub struct Particles {
            $( $(#[doc = $doc])* pub $name: Vec<$ty>, )*
            /// The families held.
            pub families: Families,
        }

        /// Every field, in record order.
        pub const FIELDS: &[FieldInfo] = &[$(FieldInfo {
            name: stringify!($name),
            family: Family::$family,
            words: <$ty as Word>::WORDS,
            bytes: std::mem::size_of::<$ty>(),
            ghost: $ghost,
            record: $record,
        }),*];

        impl Particles {
            /// `n` particles of `families`, every held field at its default.
            pub fn zeroed(n: usize, families: Families) -> Particles {
                Particles {
                    $( $name: match families.has(Family::$family) {
                        true => vec![$default; n],
                        false => Vec::new(),
                    }, )*
                    families,
                }
            }

            /// The store holding `families` only: the fields of the others
            /// are freed; those of families it gains start at their default.
            pub fn with_families(mut self, families: Families) -> Particles {
                let n = self.len();
                $( match families.has(Family::$family) {
                    true => if !self.families.has(Family::$family) {
                        self.$name = vec![$default; n];
                    },
                    false => self.$name = Vec::new(),
                } )*
                self.families = families;
                self
            }

            /// Bytes the fields hold (lengths times element sizes).
            pub fn bytes(&self) -> usize {
                0 $( + self.$name.len() * std::mem::size_of::<$ty>() )*
            }

            /// The particles at `idx`, in that order, every held field.
            pub fn select(&self, idx: &[usize]) -> Particles {
                fn take<T: Copy>(v: &[T], idx: &[usize]) -> Vec<T> {
                    match v.is_empty() {
                        true => Vec::new(),
                        false => idx.iter().map(|&i| v[i]).collect(),
                    }
                }
                Particles {
                    $( $name: take(&self.$name, idx), )*
                    families: self.families,
                }
            }

            /// Reorders every field in place: particle k becomes the old
            /// particle `order[k]` (a permutation of the store). The
            /// permutation's cycles are found once and applied to each
            /// field where it moves entries (the identity touches none),
            /// with no copy of any field
            /// ([`Cycles`](crate::particles::cycles::Cycles)).
            pub fn reorder(&mut self, order: &[usize]) {
                assert_eq!(order.len(), self.len(), "reorder: one index per particle");
                let cycles = crate::particles::cycles::Cycles::of(order);
                $( if !self.$name.is_empty() {
                    cycles.apply(&mut self.$name);
                } )*
            }

            /// Keeps the particles in `range` only, in place (no copy of
            /// the store: each field is cut and moved down).
            pub fn keep_range(&mut self, range: std::ops::Range<usize>) {
                $( if !self.$name.is_empty() {
                    self.$name.truncate(range.end);
                    self.$name.drain(..range.start);
                } )*
            }

            /// Replaces the first `n` particles with those of `front` (a
            /// store of the same families, unless this store is empty: it
            /// becomes `front`), in place: the rest move once, within each
            /// field's allocation where it has room.
            pub fn replace_front(&mut self, n: usize, front: &Particles) {
                if self.is_empty() {
                    *self = front.clone();
                    return;
                }
                assert_eq!(self.families, front.families, "replace_front: other families");
                $( if !self.$name.is_empty() || !front.$name.is_empty() {
                    self.$name.splice(..n, front.$name.iter().copied());
                } )*
            }

            /// Appends every particle of `o` (which holds the same
            /// families, unless this store is empty: it becomes `o`).
            pub fn append(&mut self, o: &Particles) {
                if self.is_empty() {
                    *self = o.clone();
                    return;
                }
                assert_eq!(self.families, o.families, "append: other families");
                $( self.$name.extend_from_slice(&o.$name); )*
            }

            /// Appends particle `i` as a record of [`Self::record_words`]
            /// words: the held fields that travel in records.
            pub fn pack_record(&self, i: usize, out: &mut Vec<u64>) {
                self.pack(i, out, false);
            }

            /// Appends the particles of records packed by a store of the
            /// same families.
            pub fn push_records(&mut self, words: &[u64]) {
                self.push(words, false);
            }

            /// Appends particle `i` as a ghost record of
            /// [`Self::ghost_words`] words.
            pub fn pack_ghost(&self, i: usize, out: &mut Vec<u64>) {
                self.pack(i, out, true);
            }

            /// Appends ghosts from their records; the fields a ghost does
            /// not carry are at their default until refreshed.
            pub fn push_ghosts(&mut self, words: &[u64]) {
                self.push(words, true);
            }

            /// Appends particle `i`'s held fields that travel in ghosts
            /// (`ghost`) or in records.
            fn pack(&self, i: usize, out: &mut Vec<u64>, ghost: bool) {
                let f = self.families;
                $( if (if ghost { $ghost } else { $record }) && f.has(Family::$family) {
                    Word::put(self.$name[i], out);
                } )*
            }

            /// Appends the particles of ghost (`ghost`) or full records;
            /// the held fields they do not carry at their default.
            fn push(&mut self, words: &[u64], ghost: bool) {
                let f = self.families;
                let width = declare::words(FIELDS, f, ghost);
                for r in words.chunks_exact(width) {
                    let mut k = 0;
                    $( if f.has(Family::$family) {
                        match if ghost { $ghost } else { $record } {
                            true => {
                                self.$name.push(<$ty as Word>::get(&r[k..]));
                                k += <$ty as Word>::WORDS;
                            }
                            false => self.$name.push($default),
                        }
                    } )*
                    let _ = k;
                }
            }
        }
    };
}
