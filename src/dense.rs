//! Small dense kernels of the floating-base and contact solves, on slices: the Cholesky
//! factorisation A = LLᵀ in place, the tree factorisation H = LᵀL by the sparsity of the
//! joint-space inertia (Featherstone 2008, §6.5), the triangular solves with L and Lᵀ, and
//! the symmetric product YᵀY (the sizes are tens: plain loops over contiguous columns beat
//! the general dynamic-size routines here).

use crate::dispatch::{dispatched, view};
use crate::scalar::Real;

/// A = LLᵀ in place (n × n, column-major; the lower triangle becomes L, the strict upper
/// triangle is left as it was). False when a pivot is not positive (A not positive definite).
/// Each step is contiguous column updates, fused multiply-adds in the AVX2 + FMA copy.
pub(crate) fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    cholesky_dispatched(a, n)
}

dispatched! {
    fn cholesky_dispatched(a: &mut [f64], n: usize) -> bool {
        view!(a);
        // The common sizes of contact systems (one to eight feet, one to four frames)
        // compiled with n known: every loop's length is then fixed and unrolled.
        match n {
            3 => cholesky(a, 3),
            6 => cholesky(a, 6),
            9 => cholesky(a, 9),
            12 => cholesky(a, 12),
            18 => cholesky(a, 18),
            24 => cholesky(a, 24),
            _ => cholesky(a, n),
        }
    }
}

/// The factorisation of [`cholesky_in_place`], for either scalar of the copies.
#[inline(always)]
fn cholesky<T: Real>(a: &mut [T], n: usize) -> bool {
    let a = &mut a[..n * n];
    for k in 0..n {
        let d = a[k * n + k].lane(0);
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        let (head, tail) = a.split_at_mut((k + 1) * n);
        let col_k = &mut head[k * n + k..];
        col_k[0] = T::splat(d);
        let inv = T::splat(1.0 / d);
        let col_k = &mut col_k[1..];
        col_k.iter_mut().for_each(|x| *x *= inv);
        // A[j.., j] −= L[j, k] · L[j.., k] for the columns j > k (lower part).
        for (off, col_j) in tail.chunks_exact_mut(n).enumerate() {
            let minus_ljk = -col_k[off];
            let j = k + 1 + off;
            col_j[j..]
                .iter_mut()
                .zip(&col_k[off..])
                .for_each(|(x, &l)| *x = minus_ljk.mul_add(l, *x));
        }
    }
    true
}

/// The smallest pivot ratio min Lᵢᵢ² / max Aᵢᵢ of a factor (its conditioning, roughly).
pub(crate) fn pivot_ratio(l: &[f64], n: usize, scale: f64) -> f64 {
    (0..n)
        .map(|i| l[i * n + i] * l[i * n + i])
        .fold(f64::INFINITY, f64::min)
        / scale.max(f64::MIN_POSITIVE)
}

/// Solves L X = B in place for the `cols` columns of B (n rows each, column-major).
pub(crate) fn solve_lower(l: &[f64], n: usize, b: &mut [f64], cols: usize) {
    for c in 0..cols {
        let x = &mut b[c * n..(c + 1) * n];
        for k in 0..n {
            if x[k] == 0.0 {
                continue;
            }
            let xk = x[k] / l[k * n + k];
            x[k] = xk;
            for (xi, li) in x[k + 1..].iter_mut().zip(&l[k * n + k + 1..(k + 1) * n]) {
                *xi -= li * xk;
            }
        }
    }
}

/// H = LᵀL in place by the tree's sparsity (Featherstone 2008, §6.5): `parent[k]` is the
/// velocity coordinate whose body carries coordinate k (`usize::MAX` for none; always below
/// k), so that Hᵢⱼ = 0 unless one of i, j is an ancestor of the other. H is n × n row-major;
/// its lower triangle becomes L (Lₖᵢ nonzero only for the ancestors i of k). O(n d²) for
/// depth d. False when a pivot is not positive.
pub(crate) fn ltl_in_place(h: &mut [f64], n: usize, parent: &[usize]) -> bool {
    ltl_dispatched(h, n, parent)
}

dispatched! {
    fn ltl_dispatched(h: &mut [f64], n: usize, parent: &[usize]) -> bool {
        view!(h);
        ltl(h, n, parent)
    }
}

/// The factorisation of [`ltl_in_place`], for either scalar of the copies. The first
/// coordinates often form a chain (0 ← 1 ← … ← c: a floating base's six, an arm's first
/// joints), below which the ancestors of j are all of 0..=j, contiguous in a row of H:
/// the walk up the parents ends there in one slice operation.
#[inline(always)]
fn ltl<T: Real>(h: &mut [T], n: usize, parent: &[usize]) -> bool {
    const NONE: usize = usize::MAX;
    let h = &mut h[..n * n];
    let chain = leading_chain(n, parent);
    for k in (0..n).rev() {
        let d = h[k * n + k].lane(0);
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        let (head, tail) = h.split_at_mut(k * n);
        let row_k = &mut tail[..n];
        row_k[k] = T::splat(d);
        let inv = T::splat(1.0 / d);
        let mut i = parent[k];
        while i != NONE && i > chain {
            row_k[i] *= inv;
            i = parent[i];
        }
        if i != NONE {
            row_k[..=i].iter_mut().for_each(|x| *x *= inv);
        }
        // H[i, j] −= L[k, i] L[k, j] for the ancestors i of k and j of i (and i itself).
        let mut i = parent[k];
        while i != NONE {
            let minus_lki = -row_k[i];
            let row_i = &mut head[i * n..(i + 1) * n];
            let mut j = i;
            while j != NONE && j > chain {
                row_i[j] = minus_lki.mul_add(row_k[j], row_i[j]);
                j = parent[j];
            }
            if j != NONE {
                row_i[..=j]
                    .iter_mut()
                    .zip(&row_k[..=j])
                    .for_each(|(x, &l)| *x = minus_lki.mul_add(l, *x));
            }
            i = parent[i];
        }
    }
    true
}

/// The smallest pivot ratio min Lᵢᵢ² / scale of a row-major factor.
pub(crate) fn ltl_pivot_ratio(l: &[f64], n: usize, scale: f64) -> f64 {
    (0..n)
        .map(|i| l[i * n + i] * l[i * n + i])
        .fold(f64::INFINITY, f64::min)
        / scale.max(f64::MIN_POSITIVE)
}

/// Solves Lᵀ Y = B in place for B of `m` columns stored row-major (n rows of m), L from
/// [`ltl_in_place`]: from the leaves to the root, each row divided by its pivot and
/// taken from its ancestors' rows. The row operations are contiguous multiply-adds, so the
/// AVX2 + FMA copy runs them four columns at a time with one rounding each.
pub(crate) fn ltl_solve_transposed_rows(
    l: &[f64],
    n: usize,
    parent: &[usize],
    y: &mut [f64],
    m: usize,
) {
    solve_transposed_rows_dispatched(l, n, parent, y, m)
}

/// Solves L X = Y in place for Y of `m` columns stored row-major (n rows of m), L from
/// [`ltl_in_place`]: from the root to the leaves, each row less its ancestors' rows, then
/// divided by its pivot. With [`ltl_solve_transposed_rows`] first: X = H⁻¹B.
pub(crate) fn ltl_solve_lower_rows(l: &[f64], n: usize, parent: &[usize], y: &mut [f64], m: usize) {
    solve_lower_rows_dispatched(l, n, parent, y, m)
}

dispatched! {
    fn solve_transposed_rows_dispatched(l: &[f64], n: usize, parent: &[usize], y: &mut [f64], m: usize) {
        view!(l, y);
        transposed_rows(l, n, parent, y, m);
    }
}

dispatched! {
    fn solve_lower_rows_dispatched(l: &[f64], n: usize, parent: &[usize], y: &mut [f64], m: usize) {
        view!(l, y);
        lower_rows(l, n, parent, y, m);
    }
}

/// The leaves-to-root sweep of [`ltl_solve_transposed_rows`], for either scalar of the copies.
#[inline(always)]
fn transposed_rows<T: Real>(l: &[T], n: usize, parent: &[usize], y: &mut [T], m: usize) {
    const NONE: usize = usize::MAX;
    for i in (0..n).rev() {
        let inv = T::ONE / l[i * n + i];
        let (head, tail) = y.split_at_mut(i * m);
        let row_i = &mut tail[..m];
        for x in row_i.iter_mut() {
            *x *= inv;
        }
        let mut j = parent[i];
        while j != NONE {
            let minus_lij = -l[i * n + j];
            for (x, &r) in head[j * m..(j + 1) * m].iter_mut().zip(row_i.iter()) {
                *x = minus_lij.mul_add(r, *x);
            }
            j = parent[j];
        }
    }
}

/// The root-to-leaves sweep of [`ltl_solve_lower_rows`], for either scalar of the copies.
#[inline(always)]
fn lower_rows<T: Real>(l: &[T], n: usize, parent: &[usize], y: &mut [T], m: usize) {
    const NONE: usize = usize::MAX;
    for i in 0..n {
        let (head, tail) = y.split_at_mut(i * m);
        let row_i = &mut tail[..m];
        let mut j = parent[i];
        while j != NONE {
            let minus_lij = -l[i * n + j];
            for (x, &r) in row_i.iter_mut().zip(&head[j * m..(j + 1) * m]) {
                *x = minus_lij.mul_add(r, *x);
            }
            j = parent[j];
        }
        let inv = T::ONE / l[i * n + i];
        for x in row_i.iter_mut() {
            *x *= inv;
        }
    }
}

/// x ← H⁻¹x with H = LᵀL from [`ltl_in_place`] (one column): Lᵀy = x, then Lx = y.
#[cfg(test)]
pub(crate) fn ltl_solve(l: &[f64], n: usize, parent: &[usize], x: &mut [f64]) {
    ltl_solve_transposed(l, n, parent, x);
    ltl_solve_lower(l, n, parent, x);
}

/// The last coordinate c of the chain 0 ← 1 ← … ← c the coordinates begin with (see
/// [`ltl`]): below it, the ancestors of j are all of 0..=j.
#[inline]
fn leading_chain(n: usize, parent: &[usize]) -> usize {
    let mut chain = 0;
    while chain + 1 < n && parent[chain + 1] == chain {
        chain += 1;
    }
    chain
}

/// x ← L⁻ᵀx (one column).
pub(crate) fn ltl_solve_transposed(l: &[f64], n: usize, parent: &[usize], x: &mut [f64]) {
    const NONE: usize = usize::MAX;
    let chain = leading_chain(n, parent);
    for i in (0..n).rev() {
        x[i] /= l[i * n + i];
        let xi = x[i];
        let row = &l[i * n..(i + 1) * n];
        let mut j = parent[i];
        while j != NONE && j > chain {
            x[j] -= row[j] * xi;
            j = parent[j];
        }
        if j != NONE {
            x[..=j]
                .iter_mut()
                .zip(&row[..=j])
                .for_each(|(x, l)| *x -= l * xi);
        }
    }
}

/// x ← L⁻¹x (one column).
pub(crate) fn ltl_solve_lower(l: &[f64], n: usize, parent: &[usize], x: &mut [f64]) {
    const NONE: usize = usize::MAX;
    let chain = leading_chain(n, parent);
    for i in 0..n {
        let row = &l[i * n..(i + 1) * n];
        let mut s = x[i];
        let mut j = parent[i];
        while j != NONE && j > chain {
            s -= row[j] * x[j];
            j = parent[j];
        }
        if j != NONE {
            s -= row[..=j]
                .iter()
                .zip(&x[..=j])
                .map(|(l, x)| l * x)
                .sum::<f64>();
        }
        x[i] = s / row[i];
    }
}

/// [`ltl_solve_transposed_rows`] for B (and so Y) whose row i is zero outside the columns
/// `range[i]` = [lo, hi) (empty when hi ≤ lo), each range containing those of the rows of
/// i's subtree (the sweep carries a row's entries to its ancestors, and to nothing else):
/// each row operation covers that range only.
pub(crate) fn ltl_solve_transposed_rows_in(
    l: &[f64],
    n: usize,
    parent: &[usize],
    y: &mut [f64],
    m: usize,
    range: &[(usize, usize)],
) {
    solve_transposed_rows_in_dispatched(l, n, parent, y, m, range)
}

dispatched! {
    fn solve_transposed_rows_in_dispatched(
        l: &[f64],
        n: usize,
        parent: &[usize],
        y: &mut [f64],
        m: usize,
        range: &[(usize, usize)],
    ) {
        view!(l, y);
        transposed_rows_in(l, n, parent, y, m, range);
    }
}

/// The leaves-to-root sweep of [`ltl_solve_transposed_rows_in`].
#[inline(always)]
fn transposed_rows_in<T: Real>(
    l: &[T],
    n: usize,
    parent: &[usize],
    y: &mut [T],
    m: usize,
    range: &[(usize, usize)],
) {
    const NONE: usize = usize::MAX;
    for i in (0..n).rev() {
        let (lo, hi) = range[i];
        if lo >= hi {
            continue;
        }
        let inv = T::ONE / l[i * n + i];
        let (head, tail) = y.split_at_mut(i * m);
        let row_i = &mut tail[lo..hi];
        row_i.iter_mut().for_each(|x| *x *= inv);
        let mut j = parent[i];
        while j != NONE {
            let minus_lij = -l[i * n + j];
            head[j * m + lo..j * m + hi]
                .iter_mut()
                .zip(row_i.iter())
                .for_each(|(x, &r)| *x = minus_lij.mul_add(r, *x));
            j = parent[j];
        }
    }
}

/// [`ltl_solve_transposed_rows`] for the `w` columns of Y (n rows of m, row-major) from
/// column `c0` on, zero outside the rows of one chain: `top` and its ancestors (a point
/// contact's three columns, say, reach only the coordinates that carry its link). The
/// sweep stays on the chain, w values a row (3 and 6 unrolled).
#[allow(clippy::too_many_arguments)]
pub(crate) fn ltl_solve_transposed_chain(
    l: &[f64],
    n: usize,
    parent: &[usize],
    y: &mut [f64],
    m: usize,
    c0: usize,
    w: usize,
    top: usize,
) {
    solve_transposed_chain_dispatched(l, n, parent, y, m, c0, w, top)
}

dispatched! {
    fn solve_transposed_chain_dispatched(
        l: &[f64],
        n: usize,
        parent: &[usize],
        y: &mut [f64],
        m: usize,
        c0: usize,
        w: usize,
        top: usize,
    ) {
        view!(l, y);
        match w {
            3 => transposed_chain::<_, 3>(l, n, parent, y, m, c0, top),
            6 => transposed_chain::<_, 6>(l, n, parent, y, m, c0, top),
            // Columns are independent: any other width one column at a time.
            _ => (c0..c0 + w).for_each(|c| transposed_chain::<_, 1>(l, n, parent, y, m, c, top)),
        }
    }
}

/// The sweep of [`ltl_solve_transposed_chain`] for W columns.
#[inline(always)]
fn transposed_chain<T: Real, const W: usize>(
    l: &[T],
    n: usize,
    parent: &[usize],
    y: &mut [T],
    m: usize,
    c0: usize,
    top: usize,
) {
    const NONE: usize = usize::MAX;
    let mut i = top;
    while i != NONE {
        let inv = T::ONE / l[i * n + i];
        let row: &mut [T; W] = (&mut y[i * m + c0..i * m + c0 + W]).try_into().unwrap();
        row.iter_mut().for_each(|x| *x *= inv);
        let yi = *row;
        let mut j = parent[i];
        while j != NONE {
            let minus_lij = -l[i * n + j];
            let row: &mut [T; W] = (&mut y[j * m + c0..j * m + c0 + W]).try_into().unwrap();
            for (x, &r) in row.iter_mut().zip(&yi) {
                *x = minus_lij.mul_add(r, *x);
            }
            j = parent[j];
        }
        i = parent[i];
    }
}

/// The block G[c0..c0+wc, d0..d0+wd] = Σᵢ Y[i, c-block]ᵀ Y[i, d-block] of G = YᵀY (m × m),
/// and its mirror, for column blocks of Y (n rows of m) zero outside the chains of `top_c`
/// and `top_d` (see [`ltl_solve_transposed_chain`]): the sum runs over their common
/// ancestors only (zero when they share none).
#[allow(clippy::too_many_arguments)]
pub(crate) fn gram_chain_block(
    y: &[f64],
    m: usize,
    parent: &[usize],
    (c0, wc, top_c): (usize, usize, usize),
    (d0, wd, top_d): (usize, usize, usize),
    g: &mut [f64],
) {
    gram_chain_block_dispatched(y, m, parent, (c0, wc, top_c), (d0, wd, top_d), g)
}

dispatched! {
    fn gram_chain_block_dispatched(
        y: &[f64],
        m: usize,
        parent: &[usize],
        c: (usize, usize, usize),
        d: (usize, usize, usize),
        g: &mut [f64],
    ) {
        // The deepest common ancestor: chains run to the root through decreasing indices.
        let (mut a, mut b) = (c.2, d.2);
        while a != b {
            if a == usize::MAX || b == usize::MAX {
                a = usize::MAX;
                break;
            }
            if a > b { a = parent[a] } else { b = parent[b] }
        }
        view!(y, g);
        match (c.1, d.1) {
            (3, 3) => gram_block::<_, 3, 3>(y, m, parent, c.0, d.0, a, g),
            (3, 6) => gram_block::<_, 3, 6>(y, m, parent, c.0, d.0, a, g),
            (6, 3) => gram_block::<_, 6, 3>(y, m, parent, c.0, d.0, a, g),
            (6, 6) => gram_block::<_, 6, 6>(y, m, parent, c.0, d.0, a, g),
            // Any other widths entry by entry.
            (wc, wd) => {
                for r in c.0..c.0 + wc {
                    for s in d.0..d.0 + wd {
                        gram_block::<_, 1, 1>(y, m, parent, r, s, a, g);
                    }
                }
            }
        }
    }
}

/// The sum of [`gram_chain_block`] over the chain of `top` for blocks of WC and WD columns.
#[inline(always)]
fn gram_block<T: Real, const WC: usize, const WD: usize>(
    y: &[T],
    m: usize,
    parent: &[usize],
    c0: usize,
    d0: usize,
    top: usize,
    g: &mut [T],
) {
    let mut acc = [[T::ZERO; WD]; WC];
    let mut k = top;
    while k != usize::MAX {
        let row = &y[k * m..(k + 1) * m];
        let yc: &[T; WC] = row[c0..c0 + WC].try_into().unwrap();
        let yd: &[T; WD] = row[d0..d0 + WD].try_into().unwrap();
        for (acc_r, &a) in acc.iter_mut().zip(yc) {
            for (x, &b) in acc_r.iter_mut().zip(yd) {
                *x = a.mul_add(b, *x);
            }
        }
        k = parent[k];
    }
    for (r, acc_r) in acc.iter().enumerate() {
        for (s, &x) in acc_r.iter().enumerate() {
            g[(c0 + r) * m + d0 + s] = x;
            g[(d0 + s) * m + c0 + r] = x;
        }
    }
}

/// G = YᵀY (m × m, full) of Y stored row-major (n rows of m), row i zero outside the
/// columns `range[i]`, as a sum of the rows' outer products over their ranges (each
/// product whole: equal-length contiguous row updates run faster than the triangle and
/// its mirror at these sizes, and G comes out exactly symmetric either way).
pub(crate) fn gram_rows(y: &[f64], n: usize, m: usize, range: &[(usize, usize)], g: &mut [f64]) {
    gram_rows_dispatched(y, n, m, range, g)
}

dispatched! {
    fn gram_rows_dispatched(y: &[f64], n: usize, m: usize, range: &[(usize, usize)], g: &mut [f64]) {
        view!(y, g);
        gram(y, n, m, range, g);
    }
}

/// The sum of [`gram_rows`], for either scalar of the copies.
#[inline(always)]
fn gram<T: Real>(y: &[T], n: usize, m: usize, range: &[(usize, usize)], g: &mut [T]) {
    let g = &mut g[..m * m];
    g.fill(T::ZERO);
    for (row, &(lo, hi)) in y[..n * m].chunks_exact(m).zip(&range[..n]) {
        if lo >= hi {
            continue;
        }
        let row = &row[lo..hi];
        for (&ya, g_a) in row.iter().zip(g[lo * m..].chunks_exact_mut(m)) {
            g_a[lo..hi]
                .iter_mut()
                .zip(row)
                .for_each(|(x, &yb)| *x = ya.mul_add(yb, *x));
        }
    }
}

/// Solves Lᵀ x = b in place (one column).
pub(crate) fn solve_upper_transposed(l: &[f64], n: usize, x: &mut [f64]) {
    for k in (0..n).rev() {
        let col = &l[k * n..(k + 1) * n];
        let s: f64 = col[k + 1..]
            .iter()
            .zip(&x[k + 1..])
            .map(|(a, b)| a * b)
            .sum();
        x[k] = (x[k] - s) / col[k];
    }
}

/// T ← A⁻¹T for T of k columns stored row-major (m rows of k), A = LLᵀ with L from
/// [`cholesky_in_place`]: each step of the two substitutions is one row operation over
/// every column at once (in the CPU's widest path).
pub(crate) fn solve_factored_rows(l: &[f64], m: usize, t: &mut [f64], k: usize) {
    solve_factored_rows_dispatched(l, m, t, k)
}

dispatched! {
    fn solve_factored_rows_dispatched(l: &[f64], m: usize, t: &mut [f64], k: usize) {
        view!(l, t);
        factored_rows(l, m, t, k);
    }
}

/// The substitutions of [`solve_factored_rows`], for either scalar of the copies.
#[inline(always)]
fn factored_rows<T: Real>(l: &[T], m: usize, t: &mut [T], k: usize) {
    let t = &mut t[..m * k];
    // L y = b: y_j = t_j / L_jj, then t_a −= L_aj y_j below it.
    for j in 0..m {
        let (head, below) = t.split_at_mut((j + 1) * k);
        let yj = &mut head[j * k..];
        let inv = T::ONE / l[j * m + j];
        yj.iter_mut().for_each(|x| *x *= inv);
        for (a, row) in (j + 1..m).zip(below.chunks_exact_mut(k)) {
            let minus_laj = -l[j * m + a];
            row.iter_mut()
                .zip(&*yj)
                .for_each(|(x, &y)| *x = minus_laj.mul_add(y, *x));
        }
    }
    // Lᵀ x = y: x_j = t_j / L_jj, then t_a −= L_ja x_j above it.
    for j in (0..m).rev() {
        let (above, tail) = t.split_at_mut(j * k);
        let xj = &mut tail[..k];
        let inv = T::ONE / l[j * m + j];
        xj.iter_mut().for_each(|x| *x *= inv);
        for (a, row) in above.chunks_exact_mut(k).enumerate() {
            let minus_lja = -l[a * m + j];
            row.iter_mut()
                .zip(&*xj)
                .for_each(|(x, &y)| *x = minus_lja.mul_add(y, *x));
        }
    }
}

/// B ← B + α·YᵀZ (`transposed`) or Z ← Z + α·Y B for Y of n rows of m and Z of n rows of
/// k, B of m rows of k, all row-major: one k-wide row operation for each nonzero entry of
/// Y (a contact's columns of Y are zero off its chain, so about half are skipped).
#[allow(clippy::too_many_arguments)]
pub(crate) fn product_rows(
    y: &[f64],
    n: usize,
    m: usize,
    z: &mut [f64],
    b: &mut [f64],
    k: usize,
    alpha: f64,
    transposed: bool,
) {
    product_rows_dispatched(y, n, m, z, b, k, alpha, transposed)
}

dispatched! {
    fn product_rows_dispatched(
        y: &[f64],
        n: usize,
        m: usize,
        z: &mut [f64],
        b: &mut [f64],
        k: usize,
        alpha: f64,
        transposed: bool,
    ) {
        view!(y, z, b);
        product(y, n, m, z, b, k, alpha, transposed);
    }
}

/// The row operations of [`product_rows`], for either scalar of the copies.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn product<T: Real>(
    y: &[T],
    n: usize,
    m: usize,
    z: &mut [T],
    b: &mut [T],
    k: usize,
    alpha: f64,
    transposed: bool,
) {
    let (z, b) = (&mut z[..n * k], &mut b[..m * k]);
    for (y_i, z_i) in y[..n * m].chunks_exact(m).zip(z.chunks_exact_mut(k)) {
        for (&yir, b_r) in y_i.iter().zip(b.chunks_exact_mut(k)) {
            if yir.lane(0) == 0.0 {
                continue;
            }
            let w = yir * T::splat(alpha);
            let (to, from): (&mut [T], &[T]) = if transposed { (b_r, z_i) } else { (z_i, b_r) };
            to.iter_mut()
                .zip(from)
                .for_each(|(x, &f)| *x = w.mul_add(f, *x));
        }
    }
}

/// x ← A⁻¹x with A = LLᵀ (one column).
pub(crate) fn solve_factored(l: &[f64], n: usize, x: &mut [f64]) {
    solve_lower(l, n, x, 1);
    solve_upper_transposed(l, n, x);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_agree_with_nalgebra() {
        // 7: any size; 6 and 12: sizes compiled with n known
        for n in [7, 6, 12] {
            let b = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 3) as f64).sin());
            let a = &b * b.transpose() + nalgebra::DMatrix::<f64>::identity(n, n);
            let mut l = a.as_slice().to_vec();
            assert!(cholesky_in_place(&mut l, n));
            let rhs: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
            let mut x = rhs.clone();
            solve_factored(&l, n, &mut x);
            let expect = a
                .clone()
                .cholesky()
                .unwrap()
                .solve(&nalgebra::DVector::from_vec(rhs));
            for i in 0..n {
                assert!((x[i] - expect[i]).abs() < 1e-12);
            }
            // three right-hand sides as rows of 3
            let rhs = nalgebra::DMatrix::<f64>::from_fn(n, 3, |i, j| (i * 3 + j) as f64 - 4.0);
            let mut t: Vec<f64> = (0..n)
                .flat_map(|i| (0..3).map(move |j| (i * 3 + j) as f64 - 4.0))
                .collect();
            solve_factored_rows(&l, n, &mut t, 3);
            let expect = a.clone().cholesky().unwrap().solve(&rhs);
            assert!((nalgebra::DMatrix::from_row_slice(n, 3, &t) - expect).amax() < 1e-12);
        }
        let mut not_pd = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut not_pd, 2));
        // the tree factorisation on a branched tree (0 ← 1 ← 2, 0 ← 3): H zero across branches
        let parent = [usize::MAX, 0, 1, 0];
        let anc = |i: usize, j: usize| {
            let (mut a, b) = (i.max(j), i.min(j));
            while a != usize::MAX && a != b {
                a = parent[a];
            }
            a == b
        };
        let h = nalgebra::DMatrix::<f64>::from_fn(4, 4, |i, j| {
            if i == j {
                4.0 + i as f64
            } else if anc(i, j) {
                0.5 + 0.1 * (i + j) as f64
            } else {
                0.0
            }
        });
        let mut l = h.as_slice().to_vec();
        assert!(ltl_in_place(&mut l, 4, &parent));
        let mut x = vec![1.0, -2.0, 0.5, 3.0];
        ltl_solve(&l, 4, &parent, &mut x);
        let expect = h
            .clone()
            .cholesky()
            .unwrap()
            .solve(&nalgebra::DVector::from_vec(vec![1.0, -2.0, 0.5, 3.0]));
        for i in 0..4 {
            assert!((x[i] - expect[i]).abs() < 1e-12, "{x:?} {expect}");
        }
        // Lᵀ Y = B by rows: YᵀY = Bᵀ H⁻¹ B
        let b = nalgebra::DMatrix::<f64>::from_fn(4, 2, |i, j| (i + 2 * j) as f64 - 1.5);
        let mut y: Vec<f64> = (0..4)
            .flat_map(|i| (0..2).map(move |j| (i + 2 * j) as f64 - 1.5))
            .collect();
        let mut y_full = y.clone();
        ltl_solve_transposed_rows(&l, 4, &parent, &mut y_full, 2);
        let range = [(0, 2); 4];
        ltl_solve_transposed_rows_in(&l, 4, &parent, &mut y, 2, &range);
        assert_eq!(y, y_full);
        let mut g = vec![0.0; 4];
        gram_rows(&y, 4, 2, &range, &mut g);
        let expect = b.transpose() * h.clone().cholesky().unwrap().inverse() * &b;
        assert!((nalgebra::DMatrix::from_column_slice(2, 2, &g) - expect).amax() < 1e-12);
    }

    #[test]
    fn chain_blocks_agree_with_the_full_solve() {
        // 0 ← 1 ← 2 and 0 ← 3 ← 4; blocks of 3 (on 2's chain), 6 (on 4's), 4 (on 1's) columns.
        const NONE: usize = usize::MAX;
        let parent = [NONE, 0, 1, 0, 3];
        let (n, blocks) = (5, [(0, 3, 2), (3, 6, 4), (9, 4, 1)]);
        let m = 13;
        let chain = |top: usize| {
            let mut on = [false; 5];
            let mut k = top;
            while k != NONE {
                on[k] = true;
                k = parent[k];
            }
            on
        };
        let mut h = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                if chain(i)[j] {
                    let x = if i == j {
                        5.0 + i as f64
                    } else {
                        0.3 + 0.1 * (i + j) as f64
                    };
                    h[i * n + j] = x;
                    h[j * n + i] = x;
                }
            }
        }
        assert!(ltl_in_place(&mut h, n, &parent));
        let mut y = vec![0.0; n * m];
        for &(c0, w, top) in &blocks {
            let on = chain(top);
            for i in (0..n).filter(|&i| on[i]) {
                for c in c0..c0 + w {
                    y[i * m + c] = ((i * 5 + c * 3) as f64).sin();
                }
            }
        }
        let mut full = y.clone();
        ltl_solve_transposed_rows(&h, n, &parent, &mut full, m);
        let mut g_full = vec![0.0; m * m];
        gram_rows(&full, n, m, &[(0, m); 5], &mut g_full);
        let mut ranged = y.clone();
        let mut range = [(usize::MAX, 0); 5];
        for &(c0, w, top) in &blocks {
            let mut k = top;
            while k != NONE {
                range[k] = (range[k].0.min(c0), range[k].1.max(c0 + w));
                k = parent[k];
            }
        }
        ltl_solve_transposed_rows_in(&h, n, &parent, &mut ranged, m, &range);
        let mut g_ranged = vec![0.0; m * m];
        gram_rows(&ranged, n, m, &range, &mut g_ranged);
        for &(c0, w, top) in &blocks {
            ltl_solve_transposed_chain(&h, n, &parent, &mut y, m, c0, w, top);
        }
        let mut g = vec![f64::NAN; m * m];
        for (a, &c) in blocks.iter().enumerate() {
            for &d in &blocks[a..] {
                gram_chain_block(&y, m, &parent, c, d, &mut g);
            }
        }
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-13);
        // B ← B − YᵀZ and Z ← Z + 2·Y B by rows, against nalgebra
        let k = 4;
        let z0: Vec<f64> = (0..n * k).map(|i| (i as f64 * 0.7).cos()).collect();
        let b0: Vec<f64> = (0..m * k).map(|i| (i as f64 * 0.3).sin()).collect();
        let (ym, zm, bm) = (
            nalgebra::DMatrix::from_row_slice(n, m, &full),
            nalgebra::DMatrix::from_row_slice(n, k, &z0),
            nalgebra::DMatrix::from_row_slice(m, k, &b0),
        );
        let (mut z, mut b) = (z0.clone(), b0.clone());
        product_rows(&full, n, m, &mut z, &mut b, k, -1.0, true);
        let b_expect = &bm - ym.transpose() * &zm;
        assert!((nalgebra::DMatrix::from_row_slice(m, k, &b) - &b_expect).amax() < 1e-13);
        product_rows(&full, n, m, &mut z, &mut b, k, 2.0, false);
        let z_expect = &zm + 2.0 * &ym * &b_expect;
        assert!((nalgebra::DMatrix::from_row_slice(n, k, &z) - z_expect).amax() < 1e-12);
        assert!(close(&y, &full) && close(&ranged, &full));
        assert!(
            close(&g, &g_full) && close(&g_ranged, &g_full),
            "{g:?}\n{g_full:?}"
        );
    }
}
