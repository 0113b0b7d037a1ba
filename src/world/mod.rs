//! The tabletop world: scene files (as `../shared/CONTRACTS.md` defines them) and their
//! validation. The simulated head camera, segmentation and physics build on these types.
//!
//! Entry points: [`Scene::from_json`], [`Scene::validate`], [`Category`], [`Color`].

pub mod camera;
pub mod image_io;
pub mod models;
pub mod physics;
mod scene;
pub mod scenes;
pub mod segment;

pub use scene::{
    Category, Color, MAX_OBJECTS, Scene, SceneError, SceneObject, Support, TABLE_RGB, Table,
};
