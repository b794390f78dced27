//! The project's own rules, checked from its files: the layering of the modules (`layering`)
//! and the documentation against the program (`docs`).

mod docs;
mod layering;
