//! URDF arms: the serial chain of revolute joints between a base link and a tip link of a URDF
//! robot, as a [`ChainParams`] with joint origins (xyz, rpy) and axes as the file gives them
//! (docs/model.md §1.4). Fixed joints on the path are merged: their transforms into the next
//! joint's origin, their child links' inertia into the moving link they hang from.

use crate::chain::{ChainParams, DhConvention, JointOrigin, LinkParams};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// Why a URDF does not give a chain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The text is not a URDF the parser reads.
    #[error("cannot parse the URDF: {0}")]
    Parse(String),
    /// A link named in the request is not in the robot.
    #[error("{field}: no link named {name:?} in the URDF")]
    NoLink {
        /// `base_link` or `tip_link`.
        field: &'static str,
        /// The name asked for.
        name: String,
    },
    /// The tip is not below the base.
    #[error("tip_link: {tip:?} is not a descendant of base_link {base:?}")]
    NotBelow {
        /// Base link name.
        base: String,
        /// Tip link name.
        tip: String,
    },
    /// A joint on the path that the chain cannot model.
    #[error(
        "joint {name:?} is {kind}: only revolute, continuous and fixed joints can be in the chain"
    )]
    Unsupported {
        /// The joint's name.
        name: String,
        /// Its type, as the URDF writes it.
        kind: String,
    },
    /// A revolute joint with an unusable axis, limit or inertial.
    #[error("joint {name:?}: {message}")]
    Joint {
        /// The joint's name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// No moving joint between base and tip.
    #[error("there is no revolute or continuous joint between {base:?} and {tip:?}")]
    NoJoints {
        /// Base link name.
        base: String,
        /// Tip link name.
        tip: String,
    },
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`: the URDF's fixed-axis roll, pitch, yaw.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner()
}

/// Roll, pitch, yaw of a rotation matrix (the inverse of [`rpy_matrix`]).
pub fn matrix_rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(*r).euler_angles();
    [roll, pitch, yaw]
}

/// A rigid body: mass (kg), centre of mass (m) and inertia about the centre of mass (kg m^2),
/// in some frame.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Body {
    m: f64,
    c: Vector3<f64>,
    i: Matrix3<f64>,
}

impl Body {
    const EMPTY: Body = Body {
        m: 0.0,
        c: Vector3::new(0.0, 0.0, 0.0),
        i: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// The body of a URDF link in the link's frame.
    fn of(link: &urdf_rs::Link) -> Body {
        let inl = &link.inertial;
        let r = rpy_matrix(inl.origin.rpy.0);
        let t = &inl.inertia;
        let ic = Matrix3::new(
            t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
        );
        Body {
            m: inl.mass.value,
            c: Vector3::from(inl.origin.xyz.0),
            i: r * ic * r.transpose(),
        }
    }

    /// The same body seen from a frame in which this body's frame has rotation `r` and
    /// origin `p`.
    fn moved(&self, r: &Matrix3<f64>, p: &Vector3<f64>) -> Body {
        Body {
            m: self.m,
            c: r * self.c + p,
            i: r * self.i * r.transpose(),
        }
    }

    /// Two bodies rigidly joined (same frame): masses add, the centre of mass is the
    /// weighted mean, inertias move to it by parallel axes.
    fn joined(&self, o: &Body) -> Body {
        let m = self.m + o.m;
        if m == 0.0 {
            return Body::EMPTY;
        }
        let c = (self.c * self.m + o.c * o.m) / m;
        let shift = |b: &Body| {
            let d = b.c - c;
            (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.m
        };
        Body {
            m,
            c,
            i: self.i + shift(self) + o.i + shift(o),
        }
    }
}

/// The chain from `base` to `tip` of the URDF `text`, with gravity `gravity_m_s2` in the base
/// frame. Per revolute or continuous joint: origin and axis as given (after the fixed joints
/// before it), `<dynamics damping>` as viscous and `friction` as Coulomb friction, `effort` as
/// the torque limit (0 or missing: infinite), `lower`/`upper` as the joint limits (a
/// continuous joint: unlimited). Links are taken only along the path; a fixed joint's child on
/// the path is merged into the moving link before it (or into the base, which does not move).
///
/// # Errors
/// [`UrdfError`] naming the link or joint.
pub fn chain_from_urdf(
    text: &str,
    base: &str,
    tip: &str,
    gravity_m_s2: [f64; 3],
) -> Result<ChainParams, UrdfError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse(e.to_string()))?;
    let link = |name: &str, field: &'static str| {
        robot
            .links
            .iter()
            .find(|l| l.name == name)
            .ok_or_else(|| UrdfError::NoLink {
                field,
                name: name.to_string(),
            })
    };
    link(base, "base_link")?;
    link(tip, "tip_link")?;
    // Walk up from the tip to the base through each link's parent joint.
    let mut path = Vec::new();
    let mut at = tip.to_string();
    while at != base {
        let j = robot
            .joints
            .iter()
            .find(|j| j.child.link == at)
            .ok_or_else(|| UrdfError::NotBelow {
                base: base.to_string(),
                tip: tip.to_string(),
            })?;
        path.push(j);
        at = j.parent.link.clone();
        if path.len() > robot.joints.len() {
            return Err(UrdfError::NotBelow {
                base: base.to_string(),
                tip: tip.to_string(),
            });
        }
    }
    path.reverse();

    struct Moving {
        origin: JointOrigin,
        body: Body,
        damping: f64,
        friction: f64,
        effort: f64,
        limits: [f64; 2],
    }
    let mut moving: Vec<Moving> = Vec::new();
    // Transform from the current moving body's frame (or the base) to the frame reached.
    let (mut r_acc, mut p_acc) = (Matrix3::identity(), Vector3::zeros());
    for j in path {
        let r_o = rpy_matrix(j.origin.rpy.0);
        let p_o = Vector3::from(j.origin.xyz.0);
        let child = link(&j.child.link, "tip_link")?;
        match j.joint_type {
            urdf_rs::JointType::Fixed => {
                p_acc += r_acc * p_o;
                r_acc *= r_o;
                if let Some(mv) = moving.last_mut() {
                    mv.body = mv.body.joined(&Body::of(child).moved(&r_acc, &p_acc));
                }
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                let axis = Vector3::from(j.axis.xyz.0);
                let n = axis.norm();
                if !(n.is_finite() && n > 0.0) {
                    return Err(UrdfError::Joint {
                        name: j.name.clone(),
                        message: format!("axis {:?} has no direction", j.axis.xyz.0),
                    });
                }
                let rot = r_acc * r_o;
                let pos = p_acc + r_acc * p_o;
                let continuous = j.joint_type == urdf_rs::JointType::Continuous;
                let (lo, hi) = (j.limit.lower, j.limit.upper);
                // URDF 1.0 leaves a missing limit at 0..0: unlimited, as a continuous joint.
                let limits = if !continuous && lo < hi {
                    [lo, hi]
                } else {
                    [f64::NEG_INFINITY, f64::INFINITY]
                };
                let dynamics = j.dynamics.clone().unwrap_or_default();
                moving.push(Moving {
                    origin: JointOrigin {
                        xyz_m: pos.into(),
                        rpy_rad: matrix_rpy(&rot),
                        axis: (axis / n).into(),
                    },
                    body: Body::of(child),
                    damping: dynamics.damping,
                    friction: dynamics.friction,
                    effort: j.limit.effort,
                    limits,
                });
                (r_acc, p_acc) = (Matrix3::identity(), Vector3::zeros());
            }
            ref other => {
                return Err(UrdfError::Unsupported {
                    name: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
    }
    if moving.is_empty() {
        return Err(UrdfError::NoJoints {
            base: base.to_string(),
            tip: tip.to_string(),
        });
    }
    let links = moving
        .into_iter()
        .map(|mv| {
            let i = mv.body.i;
            LinkParams {
                a_m: 0.0,
                alpha_rad: 0.0,
                d_m: 0.0,
                theta_offset_rad: 0.0,
                mass_kg: mv.body.m,
                com_m: mv.body.c.into(),
                inertia_kg_m2: crate::chain::inertia_entries(&i),
                motor_inertia_kg_m2: 0.0,
                gear_ratio: 1.0,
                viscous_friction_nm_s_rad: mv.damping,
                coulomb_friction_nm: mv.friction,
                torque_limit_nm: if mv.effort > 0.0 {
                    mv.effort
                } else {
                    f64::INFINITY
                },
                joint_limits_rad: mv.limits,
                joint_origin: Some(mv.origin),
            }
        })
        .collect();
    Ok(ChainParams {
        convention: DhConvention::Urdf,
        gravity_m_s2,
        links,
    })
}
