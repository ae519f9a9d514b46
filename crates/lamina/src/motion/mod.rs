//! Motion for the pick and place: the arm's kinematics (a Comau Smart SiX-class model,
//! closed-form IK), the collision model, RRT-Connect in joint space, and the five-phase
//! plan of the thesis timed into a joint trajectory (time, six joints, gripper).
//!
//! Data comes in as meshes, the table plane and grasps (from `grasp`); this module must
//! not read files nor simulate the physics (the Python front runs MuJoCo on the plan).

mod arm;
mod collide;
mod pick;
mod rrt;

pub use arm::{joint_distance, wrap, Arm, Dh};
pub use collide::{flange_for_tcp, tcp_depth, tcp_for_flange, Check, Held, World};
pub use pick::{plan_pick, GraspTarget, PhaseSpeeds, PickOptions, PickPlan, Sample};
pub use rrt::{motion_valid, rrt_connect, shortcut, RrtOptions, Q};
