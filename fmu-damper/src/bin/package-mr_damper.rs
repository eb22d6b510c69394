//! Writes `dist/mr_damper.fmu` (and the unzipped `modelDescription.xml`) from the variable
//! table and the shared library built next to this binary.
fn main() {
    model_description::package::package_main(&mr_damper::variables::INFO, mr_damper::variables::VARIABLES, "libmr_damper.so",
        &[
            ("documentation/contract.md", include_bytes!("../../../docs/contract.md")),
            ("documentation/parameters.md", include_bytes!("../../../docs/parameters.md")),
            ("documentation/design.md", include_bytes!("../../../docs/design.md")),
        ],
    );
}
