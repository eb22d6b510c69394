//! Value references (= row index of the variable tables in `fmu-*/src/variables.rs`). The
//! `model_description` test checks them against the packaged `modelDescription.xml`.

/// `mr_damper`.
pub mod damper {
    pub const V_REL: u32 = 0;
    pub const U: u32 = 1;
    pub const F: u32 = 2;
    pub const W: u32 = 3;
    pub const P_COIL: u32 = 4;
    pub const E_DISSIPATED: u32 = 5;
    pub const K_D: u32 = 6;
    pub const K_WA: u32 = 7;
    pub const K_WB: u32 = 8;
    pub const RHO: u32 = 9;
    pub const R_COIL: u32 = 10;
    pub const W_START: u32 = 11;
    /// (name, value reference, causality) of every variable, as `docs/contract.md` lists them.
    pub const ALL: &[(&str, u32, &str)] = &[
        ("v_rel", V_REL, "input"),
        ("u", U, "input"),
        ("F", F, "output"),
        ("w", W, "output"),
        ("P_coil", P_COIL, "output"),
        ("E_dissipated", E_DISSIPATED, "output"),
        ("k_d", K_D, "parameter"),
        ("k_wa", K_WA, "parameter"),
        ("k_wb", K_WB, "parameter"),
        ("rho", RHO, "parameter"),
        ("R_coil", R_COIL, "parameter"),
        ("w_start", W_START, "parameter"),
    ];
    /// Every output.
    pub const OUTPUTS: &[u32] = &[F, W, P_COIL, E_DISSIPATED];
}

/// `quarter_car`.
pub mod car {
    pub const F_D: u32 = 0;
    pub const Z_R: u32 = 1;
    pub const Z_B: u32 = 2;
    pub const Z_W: u32 = 3;
    pub const V_B: u32 = 4;
    pub const V_W: u32 = 5;
    pub const X_REL: u32 = 6;
    pub const V_REL: u32 = 7;
    pub const A_B: u32 = 8;
    pub const Z_R_USED: u32 = 9;
    pub const F_TYRE: u32 = 10;
    pub const M_B: u32 = 11;
    pub const M_W: u32 = 12;
    pub const K: u32 = 13;
    pub const K_T: u32 = 14;
    pub const C_S: u32 = 15;
    /// Integer.
    pub const ROAD: u32 = 16;
    pub const BUMP_HEIGHT: u32 = 17;
    pub const BUMP_START: u32 = 18;
    pub const BUMP_WIDTH: u32 = 19;
    pub const ROAD_FREQUENCY: u32 = 20;
    pub const ALL: &[(&str, u32, &str)] = &[
        ("F_d", F_D, "input"),
        ("z_r", Z_R, "input"),
        ("z_b", Z_B, "output"),
        ("z_w", Z_W, "output"),
        ("v_b", V_B, "output"),
        ("v_w", V_W, "output"),
        ("x_rel", X_REL, "output"),
        ("v_rel", V_REL, "output"),
        ("a_b", A_B, "output"),
        ("z_r_used", Z_R_USED, "output"),
        ("F_tyre", F_TYRE, "output"),
        ("m_b", M_B, "parameter"),
        ("m_w", M_W, "parameter"),
        ("k", K, "parameter"),
        ("k_t", K_T, "parameter"),
        ("c_s", C_S, "parameter"),
        ("road", ROAD, "parameter"),
        ("bump_height", BUMP_HEIGHT, "parameter"),
        ("bump_start", BUMP_START, "parameter"),
        ("bump_width", BUMP_WIDTH, "parameter"),
        ("road_frequency", ROAD_FREQUENCY, "parameter"),
    ];
    /// Every Real output.
    pub const OUTPUTS: &[u32] = &[Z_B, Z_W, V_B, V_W, X_REL, V_REL, A_B, Z_R_USED, F_TYRE];
    /// The continuous states.
    pub const STATES: &[u32] = &[Z_B, V_B, Z_W, V_W];
    pub const ROAD_EXTERNAL: i32 = 0;
    pub const ROAD_BUMP: i32 = 1;
    pub const ROAD_STEP: i32 = 2;
    pub const ROAD_SINE: i32 = 3;
}
