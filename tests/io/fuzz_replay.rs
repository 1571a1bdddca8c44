//! A bounded, deterministic stand-in for the `gltf_load` and `obj_load` fuzz targets (fuzz/):
//! thousands of seeded mutations of real models (truncations, bit flips, byte overwrites, chunk
//! edits, JSON number and token edits) and of small built documents, plus proptest-generated
//! accessors and raw bytes; and seeded mutations of small OBJ documents with texture
//! coordinates, normals and relative indices, and of small `.mtl` libraries. The loaders must never panic, must return within
//! a time bound, and every scene they return must pass `Scene::validate`.

use super::common;

use std::time::{Duration, Instant};

use proptest::prelude::*;

/// Per-case limit (debug build, slow CI machine): a hang or an exponential blow-up fails.
const LIMIT: Duration = Duration::from_secs(5);

fn check(bytes: &[u8], what: &str) {
    check_with(bytes, what, |b| prism_io::gltf::load_slice(b, None));
}

fn check_with(
    bytes: &[u8],
    what: &str,
    load: impl Fn(&[u8]) -> Result<prism_io::Loaded, prism_io::IoError>,
) {
    let start = Instant::now();
    let result = load(bytes);
    let took = start.elapsed();
    assert!(took < LIMIT, "{what}: took {took:?}");
    if let Ok(loaded) = result
        && let Err(e) = loaded.scene.validate()
    {
        panic!("{what}: returned an invalid scene: {e}");
    }
}

/// Mutated cases per seeded test: `PRISM_FUZZ_CASES`, 20,000 by default.
fn fuzz_cases() -> usize {
    std::env::var("PRISM_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000)
}

/// xorshift64*: small, seeded, reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "3",
    "4",
    "7",
    "255",
    "65535",
    "4294967295",
    "18446744073709551615",
    "1e39",
    "-1e39",
    "0.5",
    "5125",
    "5123",
    "5121",
    "5126",
    "5120",
    "5122",
    "34962",
    "999999999",
];
const TOKENS: &[&str] = &[
    "null",
    "true",
    "[]",
    "{}",
    "\"\"",
    "\"VEC2\"",
    "\"SCALAR\"",
    "\"MAT4\"",
    "[0]",
    "[0,0]",
];

fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    mutate_with(seed, rng, NUMBERS)
}

/// [`mutate`] with its number edits drawn from `numbers`.
fn mutate_with(seed: &[u8], rng: &mut Rng, numbers: &[&str]) -> Vec<u8> {
    let mut b = seed.to_vec();
    let edits = 1 + rng.below(4);
    for _ in 0..edits {
        if b.is_empty() {
            break;
        }
        match rng.below(8) {
            0 => b.truncate(rng.below(b.len())),
            1 => {
                for _ in 0..1 + rng.below(8) {
                    let i = rng.below(b.len());
                    b[i] ^= 1 << rng.below(8);
                }
            }
            2 => {
                let i = rng.below(b.len());
                b[i] = [0x00, 0xFF, 0x7F, 0x80, b'9', b'-', b'"', b'}'][rng.below(8)];
            }
            3 => {
                // Delete or duplicate a span.
                let i = rng.below(b.len());
                let n = rng.below(64).min(b.len() - i);
                if rng.below(2) == 0 {
                    b.drain(i..i + n);
                } else {
                    let span: Vec<u8> = b[i..i + n].to_vec();
                    b.splice(i..i, span);
                }
            }
            4 | 5 => {
                // Replace a JSON number with an interesting one.
                let starts: Vec<usize> = (0..b.len())
                    .filter(|&i| {
                        b[i].is_ascii_digit()
                            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'.'))
                    })
                    .collect();
                if starts.is_empty() {
                    continue;
                }
                let s = starts[rng.below(starts.len())];
                let mut e = s;
                while e < b.len() && (b[e].is_ascii_digit() || b".eE+-".contains(&b[e])) {
                    e += 1;
                }
                let with = numbers[rng.below(numbers.len())].as_bytes().to_vec();
                b.splice(s..e, with);
            }
            6 => {
                // Replace a value after a colon with a token.
                let colons: Vec<usize> = (0..b.len()).filter(|&i| b[i] == b':').collect();
                if colons.is_empty() {
                    continue;
                }
                let c = colons[rng.below(colons.len())] + 1;
                let mut e = c;
                while e < b.len() && !b",}]".contains(&b[e]) {
                    e += 1;
                }
                let with = TOKENS[rng.below(TOKENS.len())].as_bytes().to_vec();
                b.splice(c..e, with);
            }
            _ => {
                // Rewrite one of the .glb header or chunk-header words.
                if b.len() >= 24 && b.starts_with(b"glTF") {
                    let at = [8usize, 12, 16, 20][rng.below(4)].min(b.len() - 4);
                    let v = [0u32, 1, 11, 12, 19, 20, u32::MAX, rng.next() as u32][rng.below(8)];
                    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
    b
}

/// Small documents that exercise the paths real models do not: sparse without a view, strips,
/// colours, cameras, lights, nesting.
fn built_seeds() -> Vec<Vec<u8>> {
    use common::*;
    let mut buf = f32_bytes(&TRIANGLE);
    buf.extend(u16_bytes(&[0, 1, 2, 0]));
    buf.extend([255u8, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255]);
    let rich = gltf_with_buffer(
        &buf,
        r#""extensionsUsed":["KHR_lights_punctual"],
        "extensions":{"KHR_lights_punctual":{"lights":[{"type":"spot","spot":{"innerConeAngle":0.1,"outerConeAngle":0.4}},{"type":"point","range":3}]}},
        "cameras":[{"type":"perspective","perspective":{"yfov":0.7,"znear":0.1}},{"type":"orthographic","orthographic":{"xmag":1,"ymag":1,"znear":0,"zfar":9}}],
        "scene":0,"scenes":[{"nodes":[0,1]}],
        "nodes":[{"mesh":0,"children":[2],"scale":[-1,1,1]},{"camera":0,"translation":[0,0,4],"extensions":{"KHR_lights_punctual":{"light":0}}},{"mesh":0,"matrix":[1,0,0,0,0,1,0,0,0,0,1,0,5,0,0,1],"extensions":{"KHR_lights_punctual":{"light":1}}}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"COLOR_0":2},"indices":1,"mode":5},{"attributes":{"POSITION":0},"mode":6},{"attributes":{"POSITION":3}}]}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},
                     {"bufferView":0,"byteOffset":36,"componentType":5123,"count":4,"type":"SCALAR"},
                     {"bufferView":0,"byteOffset":44,"componentType":5121,"normalized":true,"count":3,"type":"VEC4"},
                     {"componentType":5126,"count":3,"type":"VEC3","sparse":{"count":2,"indices":{"bufferView":0,"byteOffset":36,"componentType":5123},"values":{"bufferView":0}}}],
        "bufferViews":[{"buffer":0,"byteLength":56}]"#,
    );
    vec![
        rich.into_bytes(),
        one_triangle(&TRIANGLE, r#""scale":[1,2,3]"#, "").into_bytes(),
    ]
}

#[test]
fn seeded_mutations_never_panic() {
    let mut seeds = built_seeds();
    if let Some(models) = common::models() {
        for rel in [
            "Box/glTF-Binary/Box.glb",
            "Box/glTF-Embedded/Box.gltf",
            "BoxInterleaved/glTF-Embedded/BoxInterleaved.gltf",
            "TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf",
            "SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf",
            "MeshPrimitiveModes/glTF-Embedded/MeshPrimitiveModes.gltf",
            "Duck/glTF-Binary/Duck.glb",
        ] {
            seeds.push(std::fs::read(models.join(rel)).unwrap());
        }
    }
    // Each seed loads as is.
    for (i, s) in seeds.iter().enumerate() {
        assert!(
            prism_io::gltf::load_slice(s, None).is_ok(),
            "seed {i} must load unmutated"
        );
    }
    let cases = fuzz_cases();
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let mut ok = 0;
    let mut kinds = std::collections::BTreeMap::<String, usize>::new();
    for case in 0..cases {
        let seed = &seeds[case % seeds.len()];
        let bytes = mutate(seed, &mut rng);
        check(
            &bytes,
            &format!("case {case} (seed {})", case % seeds.len()),
        );
        let kind = match prism_io::gltf::load_slice(&bytes, None) {
            Ok(_) => {
                ok += 1;
                "Ok".to_owned()
            }
            Err(e) => format!("{e:?}")
                .split([' ', '{', '('])
                .next()
                .unwrap_or("")
                .to_owned(),
        };
        *kinds.entry(kind).or_default() += 1;
    }
    println!("{cases} mutated cases: {kinds:?}");
    // Sanity: the mutations are not all fatal, and not all harmless.
    assert!(ok > 0 && ok < cases, "{ok} of {cases} mutated files loaded");
}

/// Numbers for the OBJ mutations: indices just past the elements, relative ones before the
/// first, the value whose `3·n + 2` wraps to 1 in `usize` (`(2⁶⁴ − 1) / 3 + 1`, as a 1-based
/// index), the `isize` limits, and values that are no float.
const OBJ_NUMBERS: &[&str] = &[
    "0",
    "1",
    "2",
    "3",
    "5",
    "9",
    "-1",
    "-2",
    "-4",
    "-9",
    "4294967296",
    "6148914691236517206",
    "9223372036854775807",
    "-9223372036854775808",
    "1e39",
    "nan",
    "inf",
];

/// Small OBJ documents that use what the model patches do not: texture coordinates, normals,
/// relative indices, `v//vn`, polygons, groups, lines, points, a `w` and vertex colours.
const OBJ_SEEDS: &[&str] = &[
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\n\
     f 1/1/1 2/2/1 3/3/1\nf -4/-3/-1 -2/-1/-1 -1/-2/-1\n",
    "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 1 0\nf 1//1 2//2 3//1\n\
     g b\nv 0 0 1 2\nv 1 0 1\nv 0 1 1\nv 1 1 1\nv 2 1 1\nf 4//-1 5//-2 6//2 7//1 8//1\n\
     l 1 2\np 3\n",
    "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvt 0.5 0.5 0\nvn 1 1 1\n\
     f 1/1/1 2/1/1 3/1/1\r\nf 3/-1/-1 2/-1/-1 1/-1/-1\n",
];

/// The `obj_load` target's stand-in: every seed loads as is; its mutations never panic, return
/// in time and give valid scenes. (A relative normal index past the normals read so far, and
/// a normal index whose bounds check wrapped, once made `tobj` panic.)
#[test]
fn seeded_obj_mutations_never_panic() {
    let load = |b: &[u8]| prism_io::obj::load_slice(b, None);
    for (i, s) in OBJ_SEEDS.iter().enumerate() {
        if let Err(e) = load(s.as_bytes()) {
            panic!("OBJ seed {i} must load unmutated: {e}");
        }
    }
    let cases = fuzz_cases();
    let mut rng = Rng(0x5EED_0B1E_C7ED_0002);
    let mut ok = 0;
    for case in 0..cases {
        let seed = OBJ_SEEDS[case % OBJ_SEEDS.len()].as_bytes();
        let bytes = mutate_with(seed, &mut rng, OBJ_NUMBERS);
        check_with(
            &bytes,
            &format!("OBJ case {case}: {:?}", String::from_utf8_lossy(&bytes)),
            load,
        );
        ok += usize::from(load(&bytes).is_ok());
    }
    println!("{cases} mutated OBJ cases, {ok} loaded");
    assert!(
        ok > 0 && ok < cases,
        "{ok} of {cases} mutated OBJ files loaded"
    );
}

/// Numbers for the `.mtl` mutations: in and out of range, non-finite, and no numbers at all.
const MTL_NUMBERS: &[&str] = &[
    "0", "1", "0.5", "-1", "1e39", "-1e39", "nan", "inf", "-inf", "spectral", "xyz", "",
];

/// Small `.mtl` libraries: colours of one, two and three values, a `spectral` and an `xyz`
/// colour, statements Prism does not use, names with spaces, a material named twice.
const MTL_SEEDS: &[&str] = &[
    "newmtl a\nKa 0.1 0.1 0.1\nKd 0.5 0.2 0.2\nKs 1 1 1\nNs 64\nnewmtl b\nKd 0.7\n",
    "# c\nnewmtl b\r\nKd 0.2 0.4\r\nKs spectral s.rfl 1\nKa xyz 0.1 0.2 0.3\nillum 2\nd 0.5\n",
    "newmtl a b\nmap_Kd t.png\nNs\nnewmtl a\nKd 1 0 0\nnewmtl\nKd 0 1 0\nnewmtl b\nNs 1e3\n",
];

/// An OBJ using materials `a` and `b` of the library `m.mtl`.
const MTL_OBJ: &str =
    "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n";

/// The `obj_load` target's `.mtl` half: a mutated library never makes the OBJ fail, nor panics
/// (`tobj`'s own reader panicked on a colour of one or two values), and the scene validates.
#[test]
fn seeded_mtl_mutations_never_panic() {
    let cases = fuzz_cases();
    let mut rng = Rng(0x5EED_0B1E_C7ED_0003);
    let mut skipped = 0;
    for case in 0..cases {
        let seed = MTL_SEEDS[case % MTL_SEEDS.len()].as_bytes();
        let mtl = mutate_with(seed, &mut rng, MTL_NUMBERS);
        let what = format!("MTL case {case}: {:?}", String::from_utf8_lossy(&mtl));
        let load = |obj: &[u8]| prism_io::obj::load_slice_with(obj, |_| Ok(mtl.clone()));
        check_with(MTL_OBJ.as_bytes(), &what, load);
        match load(MTL_OBJ.as_bytes()) {
            Ok(loaded) => skipped += usize::from(loaded.stats.material_statements_skipped > 0),
            Err(e) => panic!("{what}: a library made the OBJ fail: {e}"),
        }
    }
    println!("{cases} mutated MTL cases, {skipped} with statements skipped");
    assert!(skipped > 0 && skipped < cases, "{skipped} of {cases}");
}

#[test]
fn every_truncation_of_box_glb_is_an_error() {
    let Some(models) = common::models() else {
        return;
    };
    let glb = std::fs::read(models.join("Box/glTF-Binary/Box.glb")).unwrap();
    for n in 0..glb.len() {
        let start = Instant::now();
        let r = prism_io::gltf::load_slice(&glb[..n], None);
        assert!(start.elapsed() < LIMIT);
        assert!(r.is_err(), "truncated at {n} of {} bytes loaded", glb.len());
    }
}

fn accessor_json(
    count: u32,
    offset: u32,
    stride: Option<u32>,
    ctype: u32,
    ty: &str,
    norm: bool,
) -> String {
    let stride = stride.map_or(String::new(), |s| format!(r#","byteStride":{s}"#));
    format!(
        r#"{{"bufferView":VIEW{stride},"byteOffset":{offset},"componentType":{ctype},"count":{count},"type":"{ty}","normalized":{norm}}}"#
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, failure_persistence: None, ..ProptestConfig::default() })]

    /// Random accessor layouts over a fixed 64-byte buffer: bounds, strides, types, modes,
    /// sparse substitution and index values all vary.
    #[test]
    fn random_accessor_layouts_never_panic(
        count in 0u32..12, offset in 0u32..70, stride in proptest::option::of(prop_oneof![Just(0u32), Just(4), Just(12), Just(13), Just(252), 0u32..300]),
        ctype in prop_oneof![Just(5120u32), Just(5121), Just(5122), Just(5123), Just(5125), Just(5126), Just(1)],
        ty in prop_oneof![Just("SCALAR"), Just("VEC2"), Just("VEC3"), Just("VEC4"), Just("MAT4")],
        norm: bool,
        icount in 0u32..12, ioffset in 0u32..70, ictype in prop_oneof![Just(5121u32), Just(5123), Just(5125), Just(5126)],
        mode in 0u32..8, sparse in proptest::option::of((0u32..6, 0u32..70, 0u32..70)),
        view_len in 0u32..80, view_off in 0u32..80,
        bytes in proptest::collection::vec(any::<u8>(), 64),
    ) {
        let pos = accessor_json(count, offset, stride, ctype, ty, norm).replace("VIEW", "0");
        let pos = match sparse {
            Some((n, io, vo)) => pos.replace(
                r#""normalized""#,
                &format!(r#""sparse":{{"count":{n},"indices":{{"bufferView":1,"byteOffset":{io},"componentType":5121}},"values":{{"bufferView":1,"byteOffset":{vo}}}}},"normalized""#),
            ),
            None => pos,
        };
        let idx = accessor_json(icount, ioffset, None, ictype, "SCALAR", false).replace("VIEW", "1");
        let json = common::gltf_with_buffer(&bytes, &format!(
            r#""scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"COLOR_0":0,"NORMAL":0}},"indices":1,"mode":{mode}}},{{"attributes":{{"POSITION":0}},"mode":{mode}}}]}}],
            "accessors":[{pos},{idx}],
            "bufferViews":[{{"buffer":0,"byteOffset":{view_off},"byteLength":{view_len}}},{{"buffer":0,"byteLength":64}}]"#
        ));
        check(json.as_bytes(), &json);
    }

    /// Raw bytes behind a valid-looking .glb header, and raw bytes alone.
    #[test]
    fn random_bytes_never_panic(body in proptest::collection::vec(any::<u8>(), 0..256), declared in 0u32..300) {
        check(&body, "raw bytes");
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend(declared.to_le_bytes());
        glb.extend(&body);
        check(&glb, "glb with random body");
    }
}
