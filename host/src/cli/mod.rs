pub mod bench;
pub mod check;
pub mod compare;
pub mod devices;
pub mod export;
pub mod info;
pub mod render;
pub mod report;
