//! A structure-aware mutator for glTF: one field of the JSON (of a .glb's
//! JSON chunk) set to an edge value, the container rebuilt around it;
//! anything it cannot parse goes to libFuzzer's own byte mutations.

use serde_json::Value;

/// The values a field is set to: the boundaries of counts, indices,
/// offsets and sizes, non-integers, and every other JSON type.
fn edge_value(k: u32) -> Value {
    match k % 14 {
        0 => Value::from(-1),
        1 => Value::from(0),
        2 => Value::from(1),
        3 => Value::from(2_147_483_647i64),
        4 => Value::from(2_147_483_648i64),
        5 => Value::from(4_294_967_296i64),
        6 => Value::from(9_007_199_254_740_992i64),
        7 => serde_json::json!(1.0e300),
        8 => serde_json::json!(0.5),
        9 => Value::from("data:application/octet-stream;base64,AAAA"),
        10 => Value::Null,
        11 => Value::Array(vec![]),
        12 => Value::Object(Default::default()),
        _ => Value::from(true),
    }
}

/// A small deterministic generator from libFuzzer's seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }
}

/// Every node of the JSON tree, as paths of keys and indices.
fn paths(v: &Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(here.clone());
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                here.push(Step::Key(k.clone()));
                paths(child, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                here.push(Step::Index(i));
                paths(child, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone)]
enum Step {
    Key(String),
    Index(usize),
}

fn at<'a>(v: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(v, |v, s| match s {
        Step::Key(k) => &mut v[k.as_str()],
        Step::Index(i) => &mut v[*i],
    })
}

/// Set one field of `json` to an edge value; `None` if it is no JSON.
fn mutate_json(json: &[u8], rng: &mut Rng) -> Option<Vec<u8>> {
    let mut v: Value = serde_json::from_slice(json).ok()?;
    let mut all = Vec::new();
    paths(&v, &mut Vec::new(), &mut all);
    let path = &all[rng.next() as usize % all.len()];
    *at(&mut v, path) = edge_value(rng.next());
    serde_json::to_vec(&v).ok()
}

/// A .glb's JSON chunk and the rest of its chunks, if it is one.
fn split_glb(data: &[u8]) -> Option<(&[u8], &[u8])> {
    if data.len() < 20 || &data[..4] != b"glTF" || &data[16..20] != b"JSON" {
        return None;
    }
    let length = u32::from_le_bytes(data[12..16].try_into().ok()?) as usize;
    let json = data.get(20..20 + length)?;
    Some((json, &data[20 + length..]))
}

fn build_glb(json: &[u8], rest: &[u8]) -> Vec<u8> {
    let mut json = json.to_vec();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + rest.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(rest);
    out
}

/// libFuzzer's custom mutator: half the time a structural mutation (when
/// the input parses), else libFuzzer's own.
pub fn mutate(data: &mut [u8], size: usize, max_size: usize, seed: u32) -> usize {
    let mut rng = Rng(seed as u64 | 1);
    if rng.next() % 2 == 0 {
        let input = &data[..size];
        let mutated = match split_glb(input) {
            Some((json, rest)) => mutate_json(json, &mut rng).map(|j| build_glb(&j, rest)),
            None => mutate_json(input, &mut rng),
        };
        if let Some(bytes) = mutated.filter(|b| b.len() <= max_size) {
            data[..bytes.len()].copy_from_slice(&bytes);
            return bytes.len();
        }
    }
    libfuzzer_sys::fuzzer_mutate(data, size, max_size)
}
