//! The choice of compiled kernel: the world's normal laws and active
//! effects pick, once per step, the one instantiation of a contact stage
//! that applies exactly those, so a disabled effect costs nothing per
//! contact.

use serde::{Deserialize, Serialize};

use super::active::ActiveEffects;
use super::hertz::HertzLaw;
use super::law::{Effects, MixedLaw, NormalLaw};
use super::linear::LinearLaw;
use super::params::{LawKind, PairTable};

/// A set of effects as a type.
pub struct With<const FRICTION: bool, const ROLLING: bool, const DAMPING: bool, const BONDS: bool>;

impl<const F: bool, const R: bool, const D: bool, const B: bool> Effects for With<F, R, D, B> {
    const FRICTION: bool = F;
    const ROLLING: bool = R;
    const DAMPING: bool = D;
    const BONDS: bool = B;
}

/// The normal laws a world uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LawSet {
    /// Every pair is Hertz.
    Hertz,
    /// Every pair is linear.
    Linear,
    /// Both occur.
    Mixed,
}

impl LawSet {
    /// The laws of the pairs in `table` (Hertz for a table without any).
    pub fn of(table: &PairTable) -> Self {
        let mut kinds = table.used().map(|p| p.kind).peekable();
        let any = kinds.peek().is_some();
        let (mut hertz, mut linear) = (false, false);
        for k in kinds {
            hertz |= k == LawKind::Hertz;
            linear |= k == LawKind::Linear;
        }
        match (hertz, linear) {
            (false, true) if any => LawSet::Linear,
            (_, false) => LawSet::Hertz,
            _ => LawSet::Mixed,
        }
    }
}

/// Something to run with one compiled combination of law and effects.
pub trait KernelVisitor {
    /// Result.
    type Output;
    /// Runs the work with law `L` and effects `E`.
    fn visit<L: NormalLaw, E: Effects>(self) -> Self::Output;
}

/// Runs `v` with the kernel of the world's laws and active effects.
pub fn dispatch<V: KernelVisitor>(laws: LawSet, effects: &ActiveEffects, v: V) -> V::Output {
    if effects.bonds {
        by_law::<V, true>(laws, effects, v)
    } else {
        by_law::<V, false>(laws, effects, v)
    }
}

fn by_law<V: KernelVisitor, const B: bool>(
    laws: LawSet,
    effects: &ActiveEffects,
    v: V,
) -> V::Output {
    match laws {
        LawSet::Hertz => by_effects::<HertzLaw, V, B>(effects, v),
        LawSet::Linear => by_effects::<LinearLaw, V, B>(effects, v),
        LawSet::Mixed => by_effects::<MixedLaw, V, B>(effects, v),
    }
}

fn by_effects<L: NormalLaw, V: KernelVisitor, const B: bool>(
    effects: &ActiveEffects,
    v: V,
) -> V::Output {
    match (effects.friction, effects.rolling, effects.damping) {
        (false, false, false) => v.visit::<L, With<false, false, false, B>>(),
        (false, false, true) => v.visit::<L, With<false, false, true, B>>(),
        (false, true, false) => v.visit::<L, With<false, true, false, B>>(),
        (false, true, true) => v.visit::<L, With<false, true, true, B>>(),
        (true, false, false) => v.visit::<L, With<true, false, false, B>>(),
        (true, false, true) => v.visit::<L, With<true, false, true, B>>(),
        (true, true, false) => v.visit::<L, With<true, true, false, B>>(),
        (true, true, true) => v.visit::<L, With<true, true, true, B>>(),
    }
}
