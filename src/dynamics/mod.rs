//! Physics on top of rapier: the scene's bodies, the drive and the contact hooks.

pub mod contact_hooks;
pub mod drive;
pub mod periodic;
pub mod rolling_resistance;
pub mod scene;

/// What a collider is, stored in its `user_data`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColliderKind {
    Grain = 0,
    Plate = 1,
    Wall = 2,
}

impl ColliderKind {
    pub fn from_user_data(u: u128) -> ColliderKind {
        match u & 0xff {
            0 => ColliderKind::Grain,
            1 => ColliderKind::Plate,
            _ => ColliderKind::Wall,
        }
    }
}
