//! Input types of the model, named as in the kinematic model (MODEL.md) and the appendix.

use nalgebra::Matrix3;

/// Link lengths, offsets and centre-of-mass coordinates of the arm (metres).
///
/// Frames and symbols follow the kinematic model: `a1` offset of axis 2 from axis 1,
/// `a2` upper arm, `a3` elbow offset along x3, `d4` forearm length along axis 4, `d7`
/// flange to tool frame along z6. Centres of mass are given in the link's own frame:
/// S2 = (x_s2, y_s2, 0), S3 = (x_s3, y_s3, 0), S4 = (0, 0, z_s4), S5 at the wrist centre,
/// S6 = (0, 0, z_s6), and the tool's COM = (x_ct, y_ct, z_ct) in frame T.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Geometry {
    /// Offset of axis 2 from axis 1 (a1).
    pub a1: f64,
    /// Upper-arm length (a2).
    pub a2: f64,
    /// Elbow offset along x3 (a3).
    pub a3: f64,
    /// Forearm length along axis 4 (d4).
    pub d4: f64,
    /// Flange to tool frame along z6 (d7).
    pub d7: f64,
    /// x of the COM of link 2 in frame 2 (x_S2).
    pub x_s2: f64,
    /// y of the COM of link 2 in frame 2 (y_S2).
    pub y_s2: f64,
    /// x of the COM of link 3 in frame 3 (x_S3).
    pub x_s3: f64,
    /// y of the COM of link 3 in frame 3 (y_S3).
    pub y_s3: f64,
    /// z of the COM of link 4 in frame 4 (z_S4).
    pub z_s4: f64,
    /// z of the COM of link 6 in frame 6 (z_S6).
    pub z_s6: f64,
    /// x of the tool's COM in frame T (x_cT).
    pub x_ct: f64,
    /// y of the tool's COM in frame T (y_cT).
    pub y_ct: f64,
    /// z of the tool's COM in frame T (z_cT).
    pub z_ct: f64,
}

/// An inertia tensor about a body's centre of mass, in the body's frame (kg·m²).
///
/// The off-diagonal fields are the tensor entries themselves (`xy = −∫ x y dm`), as the
/// printed base parameters assume.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InertiaTensor {
    /// I_xx.
    pub xx: f64,
    /// I_yy.
    pub yy: f64,
    /// I_zz.
    pub zz: f64,
    /// I_xy (tensor entry, not the product of inertia).
    pub xy: f64,
    /// I_xz (tensor entry).
    pub xz: f64,
    /// I_yz (tensor entry).
    pub yz: f64,
}

impl InertiaTensor {
    /// The symmetric 3×3 matrix of the tensor.
    pub fn to_matrix(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.xx, self.xy, self.xz, //
            self.xy, self.yy, self.yz, //
            self.xz, self.yz, self.zz,
        )
    }
}

/// Masses (kg) and inertia tensors of links 1–6 and the tool T.
///
/// Link 1 enters the model only through `i1.zz`; `m1` is kept so that a parameter set
/// reads as the robot's data sheet does.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InertialParams {
    /// Mass of link 1.
    pub m1: f64,
    /// Mass of link 2.
    pub m2: f64,
    /// Mass of link 3.
    pub m3: f64,
    /// Mass of link 4.
    pub m4: f64,
    /// Mass of link 5.
    pub m5: f64,
    /// Mass of link 6.
    pub m6: f64,
    /// Mass of the tool.
    pub m_t: f64,
    /// Inertia tensor of link 1 about its COM.
    pub i1: InertiaTensor,
    /// Inertia tensor of link 2 about its COM.
    pub i2: InertiaTensor,
    /// Inertia tensor of link 3 about its COM.
    pub i3: InertiaTensor,
    /// Inertia tensor of link 4 about its COM.
    pub i4: InertiaTensor,
    /// Inertia tensor of link 5 about its COM.
    pub i5: InertiaTensor,
    /// Inertia tensor of link 6 about its COM.
    pub i6: InertiaTensor,
    /// Inertia tensor of the tool about its COM, in frame T.
    pub i_t: InertiaTensor,
}
