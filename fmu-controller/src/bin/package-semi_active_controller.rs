//! Writes `dist/semi_active_controller.fmu` (and the unzipped `modelDescription.xml`) from the variable table
//! and the shared library built next to this binary (or `--lib FILE`).
//!
//! `documentation/index.html` gets the sections of `fmu-controller/doc/sections.html` and, when
//! given with `--extra documentation/plot.png=FILE`, the plot (see `scripts/build`, which
//! generates it with `scripts/fmu_assets.py` from a first packaging pass).
use model_description::docs::{DocContent, Figure};

const DOC: DocContent = DocContent {
    sections: include_str!("../../doc/sections.html"),
    figures: &[Figure {
        path: "documentation/plot.png",
        caption: "The controller FMU alone, its outputs evaluated over a grid of inputs (the laws are \
                  algebraic): the continuous skyhook's coil voltage against the body velocity for three \
                  piston velocities, w = 0.9 sign(v_rel), saturated to [0, 2] V (left); the requested force \
                  of each law against the piston velocity at v_b = 0.1 m/s (right; F_desired*v_rel >= 0). \
                  Evaluated with this FMU (fmpy) by scripts/fmu_assets.py.",
    }],
};

fn main() {
    model_description::package::package_main_with(
        &semi_active_controller::variables::INFO,
        semi_active_controller::variables::VARIABLES,
        "libsemi_active_controller.so",
        &[
            ("documentation/contract.md", include_bytes!("../../../docs/contract.md")),
            ("documentation/parameters.md", include_bytes!("../../../docs/parameters.md")),
            ("documentation/semi-active.md", include_bytes!("../../../docs/semi-active.md")),
        ],
        &DOC,
    );
}
