//! Writes `dist/road.fmu` (and the unzipped `modelDescription.xml`) from the variable table
//! and the shared library built next to this binary (or `--lib FILE`).
//!
//! `documentation/index.html` gets the sections of `fmu-road/doc/sections.html` and, when
//! given with `--extra documentation/plot.png=FILE`, the plot (see `scripts/build`, which
//! generates it with `scripts/fmu_assets.py` from a first packaging pass).
use model_description::docs::{DocContent, Figure};

const DOC: DocContent = DocContent {
    sections: include_str!("../../doc/sections.html"),
    figures: &[Figure {
        path: "documentation/plot.png",
        caption: "The road FMU's ISO 8608 profiles of classes B, C and D (20 m/s, seed 1, default band): \
                  the first 10 s of z_r (left) and the spatial PSD of 200 s estimated with Welch's method \
                  against the class's reference line Gd(n0)*(n/n0)^-2 (right). Simulated with this FMU \
                  (fmpy, communication step 1 ms) by scripts/fmu_assets.py.",
    }],
};

fn main() {
    model_description::package::package_main_with(
        &road::variables::INFO,
        road::variables::VARIABLES,
        "libroad.so",
        &[
            ("documentation/contract.md", include_bytes!("../../../docs/contract.md")),
            ("documentation/parameters.md", include_bytes!("../../../docs/parameters.md")),
            ("documentation/semi-active.md", include_bytes!("../../../docs/semi-active.md")),
        ],
        &DOC,
    );
}
