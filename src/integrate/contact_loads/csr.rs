//! Compressed sparse rows: a counting sort into buckets, and a row of the result.

/// Row `row` of a CSR array built by [`bucket_into`].
pub(super) fn csr_row<'a>(offsets: &[u32], entries: &'a [u32], row: usize) -> &'a [u32] {
    &entries[offsets[row] as usize..offsets[row + 1] as usize]
}

/// A counting sort into CSR: `offsets` (one more than `buckets`) and `entries` get, bucket by
/// bucket, the values `items` puts in each, in the order it yields them; `fill` is scratch.
pub(super) fn bucket_into<T: Copy + Default>(
    buckets: usize,
    items: impl Iterator<Item = (usize, T)> + Clone,
    offsets: &mut Vec<u32>,
    entries: &mut Vec<T>,
    fill: &mut Vec<u32>,
) {
    offsets.clear();
    offsets.resize(buckets + 1, 0);
    for (bucket, _) in items.clone() {
        offsets[bucket + 1] += 1;
    }
    for b in 0..buckets {
        offsets[b + 1] += offsets[b];
    }
    entries.clear();
    entries.resize(offsets[buckets] as usize, T::default());
    fill.clear();
    fill.extend_from_slice(&offsets[..buckets]);
    for (bucket, value) in items {
        entries[fill[bucket] as usize] = value;
        fill[bucket] += 1;
    }
}
