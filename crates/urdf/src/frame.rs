//! Where a named link is on the arm: the moving body it belongs to (a body is a joint's child
//! link and every link held to it by fixed or locked joints) and the link's frame in that body's
//! frame, composed along the held joints of the file (`<origin>`, then a locked joint's motion
//! at its held value). The tool wrench and a point's Jacobian are asked at a link this way.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::view::{Motion, Pose};
use crate::UrdfArm;

fn isometry(p: &Pose) -> Isometry3<f64> {
    let [x, y, z, w] = p.quaternion;
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
    )
}

impl UrdfArm {
    /// The body (0-based, root to tip) that `link` belongs to, and `link`'s frame in the
    /// body's frame; an error naming the links of the arm when `link` is not one of them.
    pub fn frame_of(&self, link: &str) -> Result<(usize, Isometry3<f64>), String> {
        let Some(body) = self
            .body_links
            .iter()
            .position(|b| b.iter().any(|l| l == link))
        else {
            let all: Vec<String> = self
                .body_links
                .iter()
                .flatten()
                .map(|l| format!("`{l}`"))
                .collect();
            return Err(format!(
                "`{link}` is no link of the arm (root `{}` to tip `{}`); its moving links: {}",
                self.root,
                self.tip,
                all.join(", ")
            ));
        };
        let head = &self.body_links[body][0];
        // Walk up from `link` to the body's own link, composing each held joint.
        let mut pose = Isometry3::identity();
        let mut at = link.to_string();
        while at != *head {
            let joint = self
                .scene
                .joints
                .iter()
                .find(|j| j.child == at)
                .ok_or_else(|| format!("`{at}` has no parent joint on the way to `{head}`"))?;
            let axis = Unit::new_normalize(Vector3::from(joint.axis));
            let motion = match joint.motion {
                Motion::Revolute => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&axis, joint.held),
                ),
                Motion::Prismatic => Isometry3::from_parts(
                    Translation3::from(axis.into_inner() * joint.held),
                    UnitQuaternion::identity(),
                ),
                Motion::Fixed => Isometry3::identity(),
            };
            pose = isometry(&joint.origin) * motion * pose;
            at = joint.parent.clone();
        }
        Ok((body, pose))
    }
}

impl UrdfArm {
    /// The point `offset` \[m\] in the frame of link `link` (`None`: the tip), as a wrench or a
    /// point's Jacobian is asked at it: in its body's frame, with the link's axes. What every
    /// front end calls (`--wrench-at`, `Arm.wrench`, `usde_arm_point`).
    pub fn point_at(
        &self,
        link: Option<&str>,
        offset: [f64; 3],
    ) -> Result<usde_core::dynamic::Point, String> {
        if !offset.iter().all(|x| x.is_finite()) {
            return Err(format!(
                "`offset` must be 3 finite numbers [m], got {offset:?}"
            ));
        }
        let (body, pose) = self.frame_of(link.unwrap_or(&self.tip))?;
        Ok(point(body, &pose, offset))
    }
}

/// The point `offset` \[m\] in the frame of a link whose pose in body `body`'s frame is `pose`
/// ([`UrdfArm::frame_of`]): in the body's frame, with the link's axes.
fn point(body: usize, pose: &Isometry3<f64>, offset: [f64; 3]) -> usde_core::dynamic::Point {
    let p = pose * nalgebra::Point3::from(offset);
    let r = pose.rotation.to_rotation_matrix();
    let m = r.matrix();
    usde_core::dynamic::Point {
        body,
        offset: [p.x, p.y, p.z],
        axes: [
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 0)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 0)],
            m[(2, 1)],
            m[(2, 2)],
        ],
    }
}
