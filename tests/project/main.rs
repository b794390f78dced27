//! The project's own rules, checked from its files: the layering of the modules
//! (`layering`).

mod layering;
