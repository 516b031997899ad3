//! The mutator: byte-level edits for every format, and token-aware edits (numbers, strings) for
//! the text formats. Deterministic: everything comes from one [`Rng`] seeded by the caller.

/// xorshift64* (Vigna): small, fast and enough to pick mutations; no crate needed.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        // splitmix64 of the seed, so that seeds 0, 1, 2 give unrelated streams (and never 0).
        let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        Rng((z ^ (z >> 31)) | 1)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `0..n` (`n > 0`; the modulo bias is irrelevant here).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    pub fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Inputs never grow past this (the loaders' own size limits are far above; this keeps each
/// execution short).
pub const MAX_INPUT_BYTES: usize = 256 * 1024;

const INTERESTING_BYTES: [u8; 6] = [0x00, 0xff, 0x7f, 0x80, 0x01, 0xfe];

/// Numbers a text field might choke on: overflow to infinity, negative zero, past u32/i64/u64,
/// negative counts, NaN-ish words that are not JSON numbers, and plain edge values.
const INTERESTING_NUMBERS: [&str; 24] = [
    "1e309",
    "-1e309",
    "-0",
    "-0.0",
    "0",
    "1",
    "-1",
    "4294967295",
    "4294967296",
    "-4294967296",
    "2147483648",
    "9223372036854775807",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "1e-320",
    "3.4028236e38",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "Infinity",
    "1000000000",
    "65536",
];

const INTERESTING_STRINGS: [&str; 10] = ["", "..", "../../etc/passwd", "/", "\\", "a/b", " ", "\u{0}", "é", "%00"];

/// One mutation of `input`; `other` is a second seed to splice with; `text` turns on the
/// token-aware mutations.
pub fn mutate(rng: &mut Rng, input: &[u8], other: &[u8], text: bool) -> Vec<u8> {
    let mut out = input.to_vec();
    // Stack a few mutations: single edits rarely get past a parser's first check.
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        let kinds = if text { 12 } else { 8 };
        match rng.below(kinds) {
            0 => flip_bit(rng, &mut out),
            1 => set_interesting_byte(rng, &mut out),
            2 => insert_range(rng, &mut out),
            3 => delete_range(rng, &mut out),
            4 => duplicate_range(rng, &mut out),
            5 => truncate(rng, &mut out),
            6 => out = splice(rng, &out, other),
            7 => set_interesting_int(rng, &mut out),
            8 | 9 => replace_number(rng, &mut out),
            10 => replace_string(rng, &mut out),
            _ => duplicate_token_list(rng, &mut out),
        }
    }
    out.truncate(MAX_INPUT_BYTES);
    out
}

fn flip_bit(rng: &mut Rng, b: &mut [u8]) {
    if !b.is_empty() {
        let i = rng.below(b.len());
        b[i] ^= 1 << rng.below(8);
    }
}

fn set_interesting_byte(rng: &mut Rng, b: &mut [u8]) {
    if !b.is_empty() {
        let i = rng.below(b.len());
        b[i] = *rng.pick(&INTERESTING_BYTES);
    }
}

/// A little- or big-endian 16/32/64-bit edge value over the bytes at a random offset: counts,
/// lengths and sizes in binary headers.
fn set_interesting_int(rng: &mut Rng, b: &mut [u8]) {
    let width = *rng.pick(&[2usize, 4, 8]);
    if b.len() < width {
        return;
    }
    let values: [u64; 8] = [0, 1, u64::MAX, 0x7fff_ffff, 0x8000_0000, 0xffff_ffff, 0x7fff, 0x8000];
    let v = *rng.pick(&values);
    let bytes = if rng.chance(2) { v.to_le_bytes() } else { v.to_be_bytes() };
    let at = rng.below(b.len() - width + 1);
    let from = if rng.chance(2) { 0 } else { 8 - width };
    b[at..at + width].copy_from_slice(&bytes[from..from + width]);
}

fn random_range(rng: &mut Rng, len: usize) -> (usize, usize) {
    let start = rng.below(len + 1);
    let max = (len - start).min(if rng.chance(4) { 4096 } else { 32 });
    (start, start + rng.below(max + 1))
}

fn insert_range(rng: &mut Rng, b: &mut Vec<u8>) {
    let at = rng.below(b.len() + 1);
    let most = if rng.chance(8) { 1024 } else { 8 };
    let n = 1 + rng.below(most);
    let fill: Vec<u8> = if rng.chance(2) {
        vec![*rng.pick(&INTERESTING_BYTES); n]
    } else {
        (0..n).map(|_| rng.next_u64() as u8).collect()
    };
    b.splice(at..at, fill);
}

fn delete_range(rng: &mut Rng, b: &mut Vec<u8>) {
    let (s, e) = random_range(rng, b.len());
    b.drain(s..e);
}

fn duplicate_range(rng: &mut Rng, b: &mut Vec<u8>) {
    let (s, e) = random_range(rng, b.len());
    let copy = b[s..e].to_vec();
    let at = rng.below(b.len() + 1);
    let most = if rng.chance(8) { 64 } else { 2 };
    let times = 1 + rng.below(most);
    for _ in 0..times {
        if b.len() + copy.len() > MAX_INPUT_BYTES {
            break;
        }
        b.splice(at..at, copy.iter().copied());
    }
}

fn truncate(rng: &mut Rng, b: &mut Vec<u8>) {
    let n = rng.below(b.len() + 1);
    b.truncate(n);
}

/// The head of `a` up to a random point, then the tail of `b` from a random point.
fn splice(rng: &mut Rng, a: &[u8], b: &[u8]) -> Vec<u8> {
    let cut_a = rng.below(a.len() + 1);
    let cut_b = rng.below(b.len() + 1);
    let mut out = a[..cut_a].to_vec();
    out.extend_from_slice(&b[cut_b..]);
    out
}

/// Byte ranges of number tokens (`-?[0-9][0-9.eE+-]*`) in text.
fn number_spans(b: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let inside_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !inside_word {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'+' | b'-')) {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    spans
}

/// Byte ranges of the contents of `"..."` strings (escapes skipped over).
fn string_spans(b: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'"' {
            let s = i + 1;
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            spans.push((s, i.min(b.len())));
        }
        i += 1;
    }
    spans
}

fn replace_number(rng: &mut Rng, b: &mut Vec<u8>) {
    let spans = number_spans(b);
    if spans.is_empty() {
        return set_interesting_byte(rng, b);
    }
    let (s, e) = *rng.pick(&spans);
    let new: String = match rng.below(4) {
        0 | 1 => rng.pick(&INTERESTING_NUMBERS).to_string(),
        // A huge or negative count near the original.
        2 => format!("{}{}", if rng.chance(2) { "-" } else { "" }, rng.next_u64() >> rng.below(64)),
        _ => format!("{}e{}", String::from_utf8_lossy(&b[s..e]), rng.below(400)),
    };
    b.splice(s..e, new.into_bytes());
}

fn replace_string(rng: &mut Rng, b: &mut Vec<u8>) {
    let spans = string_spans(b);
    if spans.is_empty() {
        return insert_range(rng, b);
    }
    let (s, e) = *rng.pick(&spans);
    let new: Vec<u8> = match rng.below(3) {
        0 => Vec::new(),
        1 => rng.pick(&INTERESTING_STRINGS).as_bytes().to_vec(),
        // Very long: 1 KiB to 64 KiB of one letter, or the string repeated.
        _ => {
            let n = 1024usize << rng.below(7);
            if rng.chance(2) || s == e {
                vec![b'a'; n]
            } else {
                b[s..e].iter().copied().cycle().take(n).collect()
            }
        }
    };
    b.splice(s..e, new);
}

/// Repeats the text between a `[` or `{` and a following `,` many times: lists with many
/// entries (huge counts) without byte-level noise.
fn duplicate_token_list(rng: &mut Rng, b: &mut Vec<u8>) {
    let opens: Vec<usize> = b.iter().enumerate().filter(|(_, c)| matches!(c, b'[' | b'{')).map(|(i, _)| i).collect();
    if opens.is_empty() {
        return duplicate_range(rng, b);
    }
    let s = *rng.pick(&opens) + 1;
    let Some(len) = b[s..].iter().position(|&c| c == b',') else { return };
    let item = b[s..=s + len].to_vec();
    let times = 1 + rng.below(256);
    for _ in 0..times {
        if b.len() + item.len() > MAX_INPUT_BYTES {
            break;
        }
        b.splice(s..s, item.iter().copied());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_mutations() {
        let seed = br#"{"a": [1, 2.5, -3], "b": "text"}"#;
        let run = |s| {
            let mut rng = Rng::new(s);
            (0..200).map(|_| mutate(&mut rng, seed, b"other", true)).collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    #[test]
    fn tokens_are_found_in_text() {
        let b = br#"{"x1": [1, -2.5e3], "s": "a\"b"}"#;
        let nums: Vec<_> = number_spans(b).iter().map(|&(s, e)| std::str::from_utf8(&b[s..e]).unwrap()).collect();
        assert_eq!(nums, ["1", "-2.5e3"]);
        let strs: Vec<_> = string_spans(b).iter().map(|&(s, e)| std::str::from_utf8(&b[s..e]).unwrap()).collect();
        assert_eq!(strs, ["x1", "s", "a\\\"b"]);
    }

    #[test]
    fn mutations_of_an_empty_input_do_not_panic() {
        let mut rng = Rng::new(1);
        for _ in 0..10_000 {
            let m = mutate(&mut rng, b"", b"", true);
            assert!(m.len() <= MAX_INPUT_BYTES);
        }
    }
}
