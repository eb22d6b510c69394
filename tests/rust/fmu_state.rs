//! FMU states: get/set, serialization into a new instance, into an instance created after the
//! first one was freed, into a fresh process; corrupted bytes; foreign and freed pointers.
//! Every continuation is compared bit for bit.

use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiStatus;
use integration_tests::assert_bits_eq;
use integration_tests::fmi2_export::types::*;
use integration_tests::importer::{init, instantiate, reals, set};
use integration_tests::raw::{self, Inst};
use integration_tests::drive::drive;
use integration_tests::vr;
use std::path::PathBuf;
use std::process::Command;
use std::ptr::null_mut;

const H: f64 = 1e-3;
const N1: usize = 300; // t1 = 0.3 s
const N2: usize = 1200; // t2 = 1.2 s (the car's bump edges at 0.5 s and 1.0 s lie in between)
/// Every FMU of fmus.txt.
fn names() -> Vec<&'static str> {
    integration_tests::fmu_names()
}

/// The input values at step `i` of FMU `name` (the per-model table `common/drive.rs`): (value
/// references, values).
fn inputs(name: &str, i: usize) -> (Vec<u32>, Vec<f64>) {
    let d = drive(name);
    (d.input_vrs(), d.values(i as f64 * H))
}

/// Every Real output of `name`.
fn outputs(name: &str) -> Vec<u32> {
    vr::variables(name).iter().filter(|v| v.causality == "output" && v.base_type == "Real").map(|v| v.value_reference).collect()
}

/// Steps `from..to` through the fmi crate; every output after each step.
fn run(name: &str, inst: &mut InstanceCS, from: usize, to: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for i in from..to {
        let (vr, v) = inputs(name, i);
        set(inst, &vr, &v);
        let t = i as f64 * H;
        inst.do_step(t, H, true).unwrap_or_else(|e| panic!("{name}: fmi2DoStep at t = {t}: {e}"));
        out.extend(reals(inst, &outputs(name)));
    }
    out
}

/// Same through the raw importer.
fn run_raw(name: &str, inst: &Inst, from: usize, to: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for i in from..to {
        let (vr, v) = inputs(name, i);
        inst.set(&vr, &v);
        inst.step(i as f64 * H, H);
        out.extend(inst.reals(&outputs(name)));
    }
    out
}

#[test]
fn get_and_set_fmu_state_rerun_is_bit_identical() {
    for name in names() {
        let (mut a, _) = instantiate(name, "state-getset");
        init(&mut a, 0.0, None);
        run(name, &mut a, 0, N1);
        let t1 = a.last_successful_time().unwrap();
        let at_t1 = reals(&mut a, &outputs(name));
        let st = a.get_fmu_state().expect("fmi2GetFMUstate");
        let first = run(name, &mut a, N1, N2);
        a.set_fmu_state(&st).ok().expect("fmi2SetFMUstate");
        assert_eq!(a.last_successful_time().unwrap().to_bits(), t1.to_bits(), "{name}: time after fmi2SetFMUstate");
        assert_bits_eq(&reals(&mut a, &outputs(name)), &at_t1, &format!("{name}: outputs right after fmi2SetFMUstate"));
        let second = run(name, &mut a, N1, N2);
        assert_bits_eq(&first, &second, &format!("{name}: t1 -> t2 after restoring the state at t1"));
        // Restoring twice works (the state is not consumed).
        a.set_fmu_state(&st).ok().expect("fmi2SetFMUstate again");
        let third = run(name, &mut a, N1, N2);
        assert_bits_eq(&first, &third, &format!("{name}: second restore"));
    }
}

#[test]
fn serialized_state_continues_bit_identically_in_a_new_instance() {
    for name in names() {
        let (mut a, _) = instantiate(name, "ser-src");
        init(&mut a, 0.0, None);
        run(name, &mut a, 0, N1);
        let t1 = a.last_successful_time().unwrap();
        let st = a.get_fmu_state().unwrap();
        let bytes = a.serialize_fmu_state(&st).expect("serialize");
        let reference = run(name, &mut a, N1, N2);
        // A new instance (never initialized) next to the first one.
        let (mut b, _) = instantiate(name, "ser-dst");
        let sb = b.deserialize_fmu_state(&bytes).expect("fmi2DeSerializeFMUstate");
        b.set_fmu_state(&sb).ok().expect("fmi2SetFMUstate of a deserialized state");
        assert_eq!(b.last_successful_time().unwrap().to_bits(), t1.to_bits(), "{name}: time of the deserialized state");
        let cont = run(name, &mut b, N1, N2);
        assert_bits_eq(&reference, &cont, &format!("{name}: continuation in a new instance"));
        // Serializing the deserialized state gives the same bytes.
        let again = b.serialize_fmu_state(&sb).unwrap();
        assert_eq!(again, bytes, "{name}: serialize(deserialize(bytes)) != bytes");

        // Through a file, into an instance created after every other one was freed.
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("state.bin");
        std::fs::write(&file, &bytes).unwrap();
        drop(a);
        drop(b);
        let (mut c, _) = instantiate(name, "ser-file");
        let sc = c.deserialize_fmu_state(&std::fs::read(&file).unwrap()).unwrap();
        c.set_fmu_state(&sc).ok().unwrap();
        let cont = run(name, &mut c, N1, N2);
        assert_bits_eq(&reference, &cont, &format!("{name}: continuation from a file after freeing the first instance"));
        Common::terminate(&mut c).unwrap();
    }
}

const CHILD_ENV: &str = "FMU_STATE_TEST_CHILD";

/// The child half of `serialized_state_continues_in_a_fresh_process` (does nothing unless
/// spawned by it): `FMU_STATE_TEST_CHILD=<fmu>;<state file>;<output file>`.
#[test]
fn fresh_process_child() {
    let Ok(spec) = std::env::var(CHILD_ENV) else { return };
    let parts: Vec<&str> = spec.split(';').collect();
    let [name, input, output] = parts[..] else { panic!("bad {CHILD_ENV}={spec}") };
    let bytes = std::fs::read(input).unwrap();
    let (mut c, _) = instantiate(name, "child");
    let s = c.deserialize_fmu_state(&bytes).expect("child: fmi2DeSerializeFMUstate");
    c.set_fmu_state(&s).ok().expect("child: fmi2SetFMUstate");
    let out = run(name, &mut c, N1, N2);
    let raw: Vec<u8> = out.iter().flat_map(|x| x.to_bits().to_le_bytes()).collect();
    std::fs::write(output, raw).unwrap();
}

#[test]
fn serialized_state_continues_in_a_fresh_process() {
    for name in names() {
        let (mut a, _) = instantiate(name, "fresh-src");
        init(&mut a, 0.0, None);
        run(name, &mut a, 0, N1);
        let st = a.get_fmu_state().unwrap();
        let bytes = a.serialize_fmu_state(&st).unwrap();
        let reference = run(name, &mut a, N1, N2);
        let dir = tempfile::tempdir().unwrap();
        let input: PathBuf = dir.path().join("state.bin");
        let output: PathBuf = dir.path().join("out.bin");
        std::fs::write(&input, &bytes).unwrap();
        let exe = std::env::current_exe().unwrap();
        let out = Command::new(&exe)
            .args(["--exact", "fresh_process_child", "--nocapture", "--test-threads=1"])
            .env(CHILD_ENV, format!("{name};{};{}", input.display(), output.display()))
            .output()
            .unwrap_or_else(|e| panic!("cannot spawn {}: {e}", exe.display()));
        assert!(
            out.status.success(),
            "{name}: child process failed ({}):\n{}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let raw = std::fs::read(&output).unwrap_or_else(|e| panic!("{name}: the child wrote no output ({e}); did the test filter match?"));
        let cont: Vec<f64> = raw.chunks_exact(8).map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().unwrap()))).collect();
        assert_bits_eq(&reference, &cont, &format!("{name}: continuation in a fresh process"));
    }
}

/// The variants of `bytes` that must all be rejected.
fn corruptions(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let n = bytes.len();
    let mut v = Vec::new();
    for len in [0, 1, 7, 8, 12, 20, n / 2, n - 9, n - 8, n - 1] {
        v.push((format!("truncated to {len} of {n} bytes"), bytes[..len].to_vec()));
    }
    let mut longer = bytes.to_vec();
    longer.push(0);
    v.push(("one byte appended".into(), longer));
    // One bit flipped in every byte (cycling through the bit positions) ...
    for i in 0..n {
        let mut c = bytes.to_vec();
        c[i] ^= 1 << (i % 8);
        v.push((format!("bit {} of byte {i} flipped", i % 8), c));
    }
    // ... and every bit of a few bytes (magic, version, payload, checksum).
    for i in [0, 8, n / 2, n - 1] {
        for bit in 0..8 {
            let mut c = bytes.to_vec();
            c[i] ^= 1 << bit;
            v.push((format!("bit {bit} of byte {i} flipped"), c));
        }
    }
    v
}

#[test]
fn corrupted_serialized_states_are_rejected_and_change_nothing() {
    let names = names();
    for (k, &name) in names.iter().enumerate() {
        let other = names[(k + 1) % names.len()];
        let fmu = raw::load(name);
        let src = Inst::new(fmu, "corrupt-src");
        src.init(0.0, None);
        run_raw(name, &src, 0, N1);
        let st = src.get_state();
        let t_state = src.time();
        let bytes = src.serialize(st);
        let foreign = {
            let o = Inst::new(raw::load(other), "corrupt-other");
            o.init(0.0, None);
            o.step(0.0, H);
            o.serialize(o.get_state())
        };
        // The victim sits at another time, with an FMU state of its own.
        let victim = Inst::new(fmu, "corrupt-victim").recovering();
        victim.init(0.0, None);
        run_raw(name, &victim, 0, 50);
        let mut existing = victim.get_state();
        let existing_ptr = existing;
        let time_before = victim.time();
        let out_before = victim.reals(&outputs(name));

        let mut cases = corruptions(&bytes);
        cases.push((format!("a serialized state of {other}"), foreign));
        for (what, bad) in &cases {
            let mut slot: fmi2FMUstate = null_mut();
            let s = victim.deserialize_into(bad, &mut slot);
            victim.log.expect_error(s, &format!("{name}: fmi2DeSerializeFMUstate of {what}"), &["fmi2DeSerializeFMUstate"]);
            assert!(slot.is_null(), "{name}: {what}: a rejected deserialization returned a state");
            // Into an existing state: rejected, the state keeps its content.
            let s = victim.deserialize_into(bad, &mut existing);
            victim.log.expect_error(
                s,
                &format!("{name}: fmi2DeSerializeFMUstate of {what} into an existing state"),
                &["fmi2DeSerializeFMUstate"],
            );
            assert_eq!(existing, existing_ptr, "{name}: {what}: the existing state pointer was replaced");
        }
        // The instance is unchanged ...
        assert_eq!(victim.time().to_bits(), time_before.to_bits(), "{name}: time changed by rejected deserializations");
        assert_bits_eq(&victim.reals(&outputs(name)), &out_before, &format!("{name}: outputs changed by rejected deserializations"));
        // ... its own state is intact ...
        victim.log.expect_ok(victim.set_state(existing), "fmi2SetFMUstate of the existing state");
        assert_eq!(victim.time(), time_before);
        // ... and it continues exactly like an instance that never saw the bad bytes.
        let reference = Inst::new(fmu, "corrupt-reference");
        reference.init(0.0, None);
        run_raw(name, &reference, 0, 50);
        assert_bits_eq(
            &run_raw(name, &victim, 50, 400),
            &run_raw(name, &reference, 50, 400),
            &format!("{name}: continuation after rejected deserializations"),
        );
        // Positive control: the genuine bytes are accepted.
        let mut good: fmi2FMUstate = null_mut();
        victim.log.expect_ok(victim.deserialize_into(&bytes, &mut good), "genuine bytes");
        victim.log.expect_ok(victim.set_state(good), "set genuine state");
        assert_eq!(victim.time().to_bits(), t_state.to_bits(), "{name}: time of the genuine state");
        assert_bits_eq(
            &run_raw(name, &victim, N1, N1 + 100),
            &run_raw(name, &src, N1, N1 + 100),
            &format!("{name}: genuine state continuation"),
        );
        // Every rejection said why.
        let n_err = victim
            .log
            .all()
            .iter()
            .filter(|m| m.level == log::Level::Error && m.message.len() > "fmi2DeSerializeFMUstate: ".len() + 10)
            .count();
        assert!(n_err >= 2 * cases.len(), "{name}: {n_err} explanatory error messages for {} rejections", 2 * cases.len());
    }
}

#[test]
fn foreign_and_freed_fmu_state_pointers_are_rejected() {
    for name in names() {
        let fmu = raw::load(name);
        let a = Inst::new(fmu, "ptr-a").recovering();
        let b = Inst::new(fmu, "ptr-b").recovering();
        a.init(0.0, None);
        b.init(0.0, None);
        run_raw(name, &a, 0, 10);
        let sa = a.get_state();
        // A state of another instance is not dereferenced.
        let out_b = b.reals(&outputs(name));
        b.log.expect_error(b.set_state(sa), "fmi2SetFMUstate(state of another instance)", &["fmi2SetFMUstate", "FMUstate"]);
        let mut n = 0usize;
        let s = b.call(|| unsafe { (b.api().fmi2SerializedFMUstateSize)(b.c, sa, &mut n) });
        b.log.expect_error(s, "fmi2SerializedFMUstateSize(state of another instance)", &["fmi2SerializedFMUstateSize", "FMUstate"]);
        let mut sa_copy = sa;
        b.log.expect_error(b.free_state(&mut sa_copy), "fmi2FreeFMUstate(state of another instance)", &["fmi2FreeFMUstate", "FMUstate"]);
        assert_bits_eq(&b.reals(&outputs(name)), &out_b, "b unchanged");
        assert_eq!(b.time(), 0.0);
        // A freed state is rejected.
        let mut s1 = a.get_state();
        let dangling = s1;
        a.log.expect_ok(a.free_state(&mut s1), "fmi2FreeFMUstate");
        assert!(s1.is_null(), "fmi2FreeFMUstate must set *FMUstate = NULL");
        a.log.expect_error(a.set_state(dangling), "fmi2SetFMUstate(freed state)", &["fmi2SetFMUstate", "FMUstate"]);
        let mut d = dangling;
        a.log.expect_error(a.free_state(&mut d), "fmi2FreeFMUstate(freed state)", &["fmi2FreeFMUstate", "FMUstate"]);
        // Freeing NULL is a no-op.
        let mut nul: fmi2FMUstate = null_mut();
        a.log.expect_ok(a.free_state(&mut nul), "fmi2FreeFMUstate(NULL)");
        a.log.expect_ok(unsafe { (a.api().fmi2FreeFMUstate)(a.c, null_mut()) }, "fmi2FreeFMUstate(NULL pointer)");
        // fmi2GetFMUstate into an existing state overwrites it in place.
        let mut s2 = sa;
        run_raw(name, &a, 10, 20);
        let t20 = a.time();
        a.log.expect_ok(a.get_state_into(&mut s2), "fmi2GetFMUstate into an existing state");
        assert_eq!(s2, sa, "fmi2GetFMUstate into an existing state must reuse it");
        run_raw(name, &a, 20, 30);
        a.log.expect_ok(a.set_state(sa), "set the overwritten state");
        assert_eq!(a.time(), t20, "the overwritten state holds the newer time");
        // A garbage pointer into a non-NULL slot of fmi2GetFMUstate is rejected, not written.
        let mut garbage = 0x1000 as fmi2FMUstate;
        a.log.expect_error(a.get_state_into(&mut garbage), "fmi2GetFMUstate into a garbage state", &["fmi2GetFMUstate", "FMUstate"]);
        assert_eq!(garbage, 0x1000 as fmi2FMUstate);
    }
}

#[test]
fn fmu_states_survive_reset_and_restore_the_state_machine_state() {
    for name in names() {
        let fmu = raw::load(name);
        let a = Inst::new(fmu, "state-reset");
        a.init(0.0, None);
        run_raw(name, &a, 0, 100);
        let s = a.get_state();
        let t_s = a.time();
        let at = a.reals(&outputs(name));
        a.log.expect_ok(a.reset(), "reset");
        a.log.expect_ok(a.set_state(s), "fmi2SetFMUstate after fmi2Reset");
        assert_eq!(a.time().to_bits(), t_s.to_bits(), "{name}: time after restore");
        assert_bits_eq(&a.reals(&outputs(name)), &at, &format!("{name}: outputs after restore"));
        run_raw(name, &a, 100, 110);

        // A state taken in Initialization Mode restores Initialization Mode.
        // recovering: the refused fmi2DoStep below leads to Error, the state before it is restored
        let b = Inst::new(fmu, "state-init-mode").recovering();
        b.log.expect_ok(b.setup(0.0, None), "setup");
        b.log.expect_ok(b.enter_init(), "enter");
        let si = b.get_state();
        b.log.expect_ok(b.exit_init(), "exit");
        run_raw(name, &b, 0, 10);
        b.log.expect_ok(b.set_state(si), "restore the Initialization Mode state");
        b.log.expect_error(b.do_step(0.0, H), "fmi2DoStep in the restored Initialization Mode", &["fmi2DoStep", "InitializationMode"]);
        b.log.expect_ok(b.exit_init(), "fmi2ExitInitializationMode after restoring");
        let c = Inst::new(fmu, "state-init-ref");
        c.init(0.0, None);
        assert_bits_eq(&run_raw(name, &b, 0, 100), &run_raw(name, &c, 0, 100), &format!("{name}: run after restoring the initial state"));
    }
}

/// FNV-1a 64, the checksum of the serialized format (fmi2-export/src/snapshot.rs).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Re-seal `body` (everything but the checksum) with a valid checksum.
fn seal(mut body: Vec<u8>) -> Vec<u8> {
    let sum = fnv1a(&body);
    body.extend_from_slice(&sum.to_le_bytes());
    body
}

/// Offsets of the documented header fields: (guid string start, guid length, payload-length
/// field offset, payload start).
fn layout(bytes: &[u8]) -> (usize, usize, usize, usize) {
    assert_eq!(&bytes[..8], b"RSFMU2ST", "documented magic bytes");
    let id_len = u16::from_le_bytes([bytes[12], bytes[13]]) as usize;
    let g = 14 + id_len;
    let guid_len = u16::from_le_bytes([bytes[g], bytes[g + 1]]) as usize;
    let plen_at = g + 2 + guid_len;
    (g + 2, guid_len, plen_at, plen_at + 8)
}

/// States whose checksum is valid but whose content is not acceptable are rejected by the
/// later checks (version, GUID, lengths, payload decoding), without huge allocations.
#[test]
fn crafted_states_with_valid_checksums_are_rejected() {
    for name in names() {
        let fmu = raw::load(name);
        // recovering: each refusal leads to Error, the state before it is restored
        let i = Inst::new(fmu, "crafted").recovering();
        i.init(0.0, None);
        run_raw(name, &i, 0, 10);
        let bytes = i.serialize(i.get_state());
        let n = bytes.len();
        let body = bytes[..n - 8].to_vec();
        assert_eq!(seal(body.clone()), bytes, "{name}: the checksum is FNV-1a 64 of the preceding bytes, as documented");
        let (guid_at, guid_len, plen_at, payload_at) = layout(&bytes);
        assert_eq!(&bytes[guid_at..guid_at + guid_len], fmu.guid.as_bytes(), "{name}: the state carries the GUID");
        let mut cases: Vec<(&str, Vec<u8>, &str)> = Vec::new();
        assert_eq!(&body[8..12], &2u32.to_le_bytes(), "{name}: this build writes format version 2");
        // version 1 (before Model Exchange: no interface, no event time in the payload) and a
        // future version 3
        let mut b = body.clone();
        b[8..12].copy_from_slice(&1u32.to_le_bytes());
        cases.push(("format version 1", seal(b), "version"));
        let mut b = body.clone();
        b[8..12].copy_from_slice(&3u32.to_le_bytes());
        cases.push(("format version 3", seal(b), "version"));
        let mut b = body.clone();
        let k = guid_at + guid_len / 2;
        b[k] = if b[k] == b'0' { b'1' } else { b'0' };
        cases.push(("another GUID of the same model", seal(b), "GUID"));
        for bogus_len in [u64::MAX, 1 << 40, (n - payload_at - 8 + 1) as u64] {
            let mut b = body.clone();
            b[plen_at..plen_at + 8].copy_from_slice(&bogus_len.to_le_bytes());
            cases.push(("a payload length beyond the data", seal(b), "truncated"));
        }
        let mut b = body.clone();
        let real_len = u64::from_le_bytes(b[plen_at..plen_at + 8].try_into().unwrap());
        b[plen_at..plen_at + 8].copy_from_slice(&(real_len - 1).to_le_bytes());
        cases.push(("a payload length one short (trailing byte)", seal(b), "trailing"));
        let mut b = body.clone();
        for x in &mut b[payload_at..] {
            *x = 0xff;
        }
        cases.push(("a payload of 0xff bytes", seal(b), "decode"));
        for (what, bad, reason) in cases {
            let mut slot: fmi2FMUstate = null_mut();
            let s = i.deserialize_into(&bad, &mut slot);
            i.log.expect_error(s, &format!("{name}: {what}"), &["fmi2DeSerializeFMUstate"]);
            let all = i.log.all();
            let last = &all.last().unwrap().message;
            assert!(last.contains(reason), "{name}: {what}: the message does not say `{reason}`: {last}");
            assert!(slot.is_null());
        }
        still_ok(&i, name);
    }
}

fn still_ok(i: &Inst, name: &str) {
    let t = i.time();
    let (vr, v) = inputs(name, 0);
    i.set(&vr, &v);
    i.step(t, H);
}

/// fmi2SerializeFMUstate checks the buffer size.
#[test]
fn serialize_checks_the_buffer_size() {
    for name in names() {
        let i = Inst::new(raw::load(name), "ser-size");
        i.init(0.0, None);
        let st = i.get_state();
        let good = i.serialize(st);
        let mut buf = vec![0u8; good.len() - 1];
        let s = unsafe { (i.api().fmi2SerializeFMUstate)(i.c, st, buf.as_mut_ptr() as *mut fmi2Byte, buf.len()) };
        let small = (good.len() - 1).to_string();
        i.log.expect_error(s, "buffer one byte too small", &["fmi2SerializeFMUstate", &small]);
        assert!(buf.iter().all(|&b| b == 0), "{name}: a rejected serialization wrote into the buffer");
        let mut big = vec![0xaau8; good.len() + 16];
        let s = unsafe { (i.api().fmi2SerializeFMUstate)(i.c, st, big.as_mut_ptr() as *mut fmi2Byte, big.len()) };
        i.log.expect_ok(s, "a larger buffer");
        assert_eq!(&big[..good.len()], &good[..]);
        assert!(big[good.len()..].iter().all(|&b| b == 0xaa), "{name}: wrote past the serialized size");
    }
}

/// A state whose bytes were crafted with a valid checksum must still pass the range checks
/// every fmi2SetReal applies (here R_coil = 0 and w = 5, with |w| <= 1).
#[test]
fn crafted_state_content_is_range_checked() {
    let i = Inst::new(raw::load("mr_damper"), "crafted-content");
    i.init(0.0, None);
    let bytes = i.serialize(i.get_state());
    let (_, _, _, p) = layout(&bytes);
    // bincode of Snapshot<MrDamper> (init(0, None)), format version 2: interface u32, event
    // time, state u32, time, start_time, stop_time None (1 byte), tolerance None (1 byte), k_d,
    // k_wa, k_wb, rho, voltage_law (u32), R_coil, w_start, v_rel, u, v_rel_der, u_der, w, energy
    // (fmu-damper/src/model.rs).
    let at = |field: usize| p + 34 + 8 * field + if field >= 4 { 4 } else { 0 };
    let mut body = bytes[..bytes.len() - 8].to_vec();
    assert_eq!(&body[at(4)..at(5)], &1.0f64.to_le_bytes(), "layout assumption: R_coil = 1 at field 4");
    body[at(4)..at(5)].copy_from_slice(&0.0f64.to_le_bytes());
    body[at(10)..at(11)].copy_from_slice(&5.0f64.to_le_bytes());
    let bad = seal(body.clone());
    let mut slot: fmi2FMUstate = null_mut();
    let s = i.deserialize_into(&bad, &mut slot);
    i.log.expect_error(s, "deserialize a state with R_coil = 0 and w = 5", &["fmi2DeSerializeFMUstate", "R_coil"]);
    // w = 5 alone (R_coil restored) is caught by the model's own check.
    body[at(4)..at(5)].copy_from_slice(&1.0f64.to_le_bytes());
    let s = i.deserialize_into(&seal(body), &mut slot);
    i.log.expect_error(s, "deserialize a state with w = 5", &["fmi2DeSerializeFMUstate", "w = 5"]);
}
