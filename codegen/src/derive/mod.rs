//! Derivation from the robot's model (`spec.model`): quantities built symbolically, as
//! canonical nodes of the DAG, from the frame table rather than copied from the appendix.
//!
//! Nothing here knows the paper's names: bodies are indices into the model, joints are
//! the model's joint-angle expressions, parameters are whatever symbols the table uses.

pub mod crba;
pub mod derivatives;
pub mod dynamics;
pub mod kinematics;

use crate::dag::{Dag, NodeId};
use dynamics_spec::{Axis, Rotation};
use std::fmt;

/// Why a derivation could not be built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeriveError(pub String);

impl fmt::Display for DeriveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DeriveError {}

/// A 3-vector of DAG nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Vec3(pub [NodeId; 3]);

impl Vec3 {
    /// (0, 0, 0).
    pub fn zero(dag: &mut Dag) -> Vec3 {
        Vec3([dag.constant(0.0); 3])
    }

    /// The unit vector along an axis, scaled by `k`.
    pub fn along(dag: &mut Dag, axis: Axis, k: NodeId) -> Vec3 {
        let z = dag.constant(0.0);
        let mut v = [z; 3];
        v[axis_index(axis)] = k;
        Vec3(v)
    }

    /// a + b.
    pub fn add(self, dag: &mut Dag, b: Vec3) -> Vec3 {
        Vec3(std::array::from_fn(|i| dag.add(&[self.0[i], b.0[i]])))
    }

    /// a + b + c + …
    pub fn sum(dag: &mut Dag, vs: &[Vec3]) -> Vec3 {
        Vec3(std::array::from_fn(|i| {
            let terms: Vec<NodeId> = vs.iter().map(|v| v.0[i]).collect();
            dag.add(&terms)
        }))
    }

    /// k · a.
    pub fn scale(self, dag: &mut Dag, k: NodeId) -> Vec3 {
        Vec3(std::array::from_fn(|i| dag.mul(&[k, self.0[i]])))
    }

    /// a × b.
    pub fn cross(self, dag: &mut Dag, b: Vec3) -> Vec3 {
        let (a, b) = (self.0, b.0);
        let mut comp = |i: usize, j: usize| {
            let p = dag.mul(&[a[i], b[j]]);
            let n = dag.mul(&[a[j], b[i]]);
            dag.sub(p, n)
        };
        Vec3([comp(1, 2), comp(2, 0), comp(0, 1)])
    }

    /// a · b.
    pub fn dot(self, dag: &mut Dag, b: Vec3) -> NodeId {
        let terms: Vec<NodeId> = (0..3).map(|i| dag.mul(&[self.0[i], b.0[i]])).collect();
        dag.add(&terms)
    }

    /// Rᵀ a for an exact rotation R: a parent vector in child coordinates.
    pub fn rotate_back(self, dag: &mut Dag, r: Rotation) -> Vec3 {
        Vec3(std::array::from_fn(|j| {
            let terms: Vec<NodeId> = (0..3)
                .filter(|&i| r.0[i][j] != 0)
                .map(|i| {
                    let k = dag.constant(f64::from(r.0[i][j]));
                    dag.mul(&[k, self.0[i]])
                })
                .collect();
            dag.add(&terms)
        }))
    }

    /// R a for an exact rotation R: a child vector in parent coordinates.
    pub fn rotate(self, dag: &mut Dag, r: Rotation) -> Vec3 {
        let t = Rotation(std::array::from_fn(|i| std::array::from_fn(|j| r.0[j][i])));
        self.rotate_back(dag, t)
    }
}

/// 0, 1, 2 for x, y, z.
pub fn axis_index(axis: Axis) -> usize {
    match axis {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    }
}
