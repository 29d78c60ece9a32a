pub mod bench;
pub mod check;
pub mod compare;
pub mod devices;
pub mod info;
pub mod render;
pub mod scene;
