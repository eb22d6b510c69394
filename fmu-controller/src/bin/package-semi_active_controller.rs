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
        caption: "The controller FMU in the loop of the quarter car (quarter_car + mr_damper + this FMU + road, \
                  ISO 8608 class C at 20 m/s, seed 1, fmu-master Jacobi 1 ms): the coil voltage of the \
                  continuous skyhook law (left) and the requested force against the piston velocity \
                  (right; the passivity rule keeps F_desired*v_rel >= 0). Simulated by scripts/fmu_assets.py.",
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
