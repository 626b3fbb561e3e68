//! A least-significant-digit radix sort of 64-bit keys by their high 32 bits, for the mesh
//! passes that order (key, index) pairs packed as key · 2³² + index: three passes of eleven
//! bits, each a histogram (all three made in one read) and a scatter, and stable, so keys come
//! out ordered by (key, index) when they went in in index order. On a million keys it is a
//! few milliseconds on one core, where a comparison sort takes several times that.

/// Sorts `keys` by their high 32 bits, keeping the order of equal ones.
pub(crate) fn sort_by_high32(keys: &mut Vec<u64>) {
    const BITS: u32 = 11;
    const BUCKETS: usize = 1 << BITS;
    let n = keys.len();
    if n < 2 {
        return;
    }
    let digit = |k: u64, pass: u32| ((k >> (32 + pass * BITS)) as usize) & (BUCKETS - 1);
    let mut count = vec![[0usize; BUCKETS]; 3];
    for &k in keys.iter() {
        for (pass, c) in count.iter_mut().enumerate() {
            c[digit(k, pass as u32)] += 1;
        }
    }
    let mut tmp = vec![0u64; n];
    for (pass, c) in count.iter().enumerate() {
        if c.contains(&n) {
            continue; // every key has the same digit: the pass would change nothing
        }
        let mut start = [0usize; BUCKETS];
        let mut sum = 0;
        for (s, &x) in start.iter_mut().zip(c.iter()) {
            *s = sum;
            sum += x;
        }
        for &k in keys.iter() {
            let d = digit(k, pass as u32);
            tmp[start[d]] = k;
            start[d] += 1;
        }
        std::mem::swap(keys, &mut tmp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorts_like_a_stable_sort_by_the_high_half() {
        let mut r = crate::test_rng::Rng(0x853C_49E6_748F_EA9B);
        for (n, spread) in [
            (0, 1u64),
            (1, 1),
            (5, 3),
            (1000, 7),
            (100_000, 1 << 32),
            (50_000, 1 << 20),
        ] {
            let keys: Vec<u64> = (0..n as u64)
                .map(|i| (r.next_u64() % spread) << 32 | i)
                .collect();
            let mut want = keys.clone();
            want.sort_by_key(|k| k >> 32);
            let mut got = keys;
            sort_by_high32(&mut got);
            assert_eq!(got, want, "{n} keys below {spread}");
        }
    }
}
