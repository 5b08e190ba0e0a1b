//! Small dense kernels of the floating-base and contact solves, on slices: the Cholesky
//! factorisation A = LLᵀ in place, the tree factorisation H = LᵀL by the sparsity of the
//! joint-space inertia (Featherstone 2008, §6.5), the triangular solves with L and Lᵀ, and
//! the symmetric product YᵀY (the sizes are tens: plain loops over contiguous columns beat
//! the general dynamic-size routines here).

use crate::dispatch::{dispatched, view};
use crate::scalar::Real;

/// A = LLᵀ in place (n × n, column-major; the lower triangle becomes L, the strict upper
/// triangle is left as it was). False when a pivot is not positive (A not positive definite).
pub(crate) fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    for k in 0..n {
        let d = a[k * n + k];
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        a[k * n + k] = d;
        let inv = 1.0 / d;
        for x in &mut a[k * n + k + 1..k * n + n] {
            *x *= inv;
        }
        // A[k+1.., j] -= L[j, k] · L[k+1.., k] for the columns j > k (lower part).
        for j in k + 1..n {
            let ljk = a[k * n + j];
            if ljk == 0.0 {
                continue;
            }
            let (head, tail) = a.split_at_mut(j * n);
            let col_k = &head[k * n + j..k * n + n];
            for (x, l) in tail[j..n].iter_mut().zip(col_k) {
                *x -= ljk * l;
            }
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
    const NONE: usize = usize::MAX;
    for k in (0..n).rev() {
        let d = h[k * n + k];
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        h[k * n + k] = d;
        let mut i = parent[k];
        while i != NONE {
            h[k * n + i] /= d;
            i = parent[i];
        }
        let mut i = parent[k];
        while i != NONE {
            let lki = h[k * n + i];
            let mut j = i;
            while j != NONE {
                h[i * n + j] -= lki * h[k * n + j];
                j = parent[j];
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

/// For each coordinate k of a depth-first tree (`parent[k] < k`, `usize::MAX` for a root)
/// the end of its subtree's contiguous range [k, end_k).
pub(crate) fn subtree_ends(parent: &[usize]) -> Vec<usize> {
    let n = parent.len();
    let mut end: Vec<usize> = (1..=n).collect();
    for k in (0..n).rev() {
        if parent[k] != usize::MAX {
            end[parent[k]] = end[parent[k]].max(end[k]);
        }
    }
    end
}

/// H⁻¹ (n × n, row-major, full) into `out` from H = LᵀL ([`ltl_in_place`]), by the two
/// sweeps on the identity's rows with their sparsity: L⁻ᵀ's row i is nonzero only on the
/// coordinates of i's subtree, the contiguous range [i, end_i) (`parent[k] < k`, a
/// depth-first order), and by symmetry the root-to-leaves sweep needs row i's columns
/// from i on only (its ancestors' rows are computed from theirs on, which include them);
/// the lower triangle is then mirrored.
/// `end` is [`subtree_ends`] of `parent`.
pub(crate) fn ltl_inverse_rows(
    l: &[f64],
    n: usize,
    parent: &[usize],
    end: &[usize],
    out: &mut [f64],
) {
    let out = &mut out[..n * n];
    out.fill(0.0);
    for r in 0..n {
        out[r * n + r] = 1.0;
    }
    inverse_rows_dispatched(l, n, parent, end, out);
    for i in 0..n {
        for j in 0..i {
            out[i * n + j] = out[j * n + i];
        }
    }
}

dispatched! {
    fn inverse_rows_dispatched(l: &[f64], n: usize, parent: &[usize], end: &[usize], y: &mut [f64]) {
        view!(l, y);
        inverse_rows(l, n, parent, end, y);
    }
}

/// The two sweeps of [`ltl_inverse_rows`] on the identity's rows, for either scalar.
#[inline(always)]
fn inverse_rows<T: Real>(l: &[T], n: usize, parent: &[usize], end: &[usize], y: &mut [T]) {
    const NONE: usize = usize::MAX;
    for i in (0..n).rev() {
        let (lo, hi) = (i, end[i]);
        let inv = T::ONE / l[i * n + i];
        let (head, tail) = y.split_at_mut(i * n);
        let row_i = &mut tail[lo..hi];
        for x in row_i.iter_mut() {
            *x *= inv;
        }
        let mut j = parent[i];
        while j != NONE {
            let minus_lij = -l[i * n + j];
            for (x, &r) in head[j * n + lo..j * n + hi].iter_mut().zip(row_i.iter()) {
                *x = minus_lij.mul_add(r, *x);
            }
            j = parent[j];
        }
    }
    for i in 0..n {
        let (head, tail) = y.split_at_mut(i * n);
        let row_i = &mut tail[i..n];
        let mut j = parent[i];
        while j != NONE {
            let minus_lij = -l[i * n + j];
            for (x, &r) in row_i.iter_mut().zip(&head[j * n + i..(j + 1) * n]) {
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

/// x ← L⁻ᵀx (one column).
pub(crate) fn ltl_solve_transposed(l: &[f64], n: usize, parent: &[usize], x: &mut [f64]) {
    const NONE: usize = usize::MAX;
    for i in (0..n).rev() {
        x[i] /= l[i * n + i];
        let xi = x[i];
        let mut j = parent[i];
        while j != NONE {
            x[j] -= l[i * n + j] * xi;
            j = parent[j];
        }
    }
}

/// x ← L⁻¹x (one column).
pub(crate) fn ltl_solve_lower(l: &[f64], n: usize, parent: &[usize], x: &mut [f64]) {
    const NONE: usize = usize::MAX;
    for i in 0..n {
        let mut s = x[i];
        let mut j = parent[i];
        while j != NONE {
            s -= l[i * n + j] * x[j];
            j = parent[j];
        }
        x[i] = s / l[i * n + i];
    }
}

/// G = YᵀY (m × m, full) of Y stored row-major (n rows of m), as a sum of the rows' outer
/// products.
pub(crate) fn gram_rows(y: &[f64], n: usize, m: usize, g: &mut [f64]) {
    g[..m * m].fill(0.0);
    for row in y[..n * m].chunks_exact(m) {
        for (a, &ya) in row.iter().enumerate() {
            if ya != 0.0 {
                for (x, yb) in g[a * m + a..(a + 1) * m].iter_mut().zip(&row[a..]) {
                    *x += ya * yb;
                }
            }
        }
    }
    for a in 0..m {
        for b in a + 1..m {
            g[b * m + a] = g[a * m + b];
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

/// R ← A⁻¹R for the k columns of R (column-major m × k, each column's m values contiguous),
/// A = LLᵀ with L from [`cholesky_in_place`]: the columns gathered into rows of k values in
/// `t` (m·k scratch), so that each step of the two substitutions is one row operation over
/// every column at once (in the CPU's widest path).
pub(crate) fn solve_factored_columns(l: &[f64], m: usize, r: &mut [f64], k: usize, t: &mut [f64]) {
    solve_factored_columns_dispatched(l, m, r, k, t)
}

dispatched! {
    fn solve_factored_columns_dispatched(l: &[f64], m: usize, r: &mut [f64], k: usize, t: &mut [f64]) {
        view!(l, r, t);
        factored_columns(l, m, r, k, t);
    }
}

/// The substitutions of [`solve_factored_columns`], for either scalar of the copies.
#[inline(always)]
fn factored_columns<T: Real>(l: &[T], m: usize, r: &mut [T], k: usize, t: &mut [T]) {
    let (r, t) = (&mut r[..m * k], &mut t[..m * k]);
    for (c, col) in r.chunks_exact(m).enumerate() {
        for (a, &x) in col.iter().enumerate() {
            t[a * k + c] = x;
        }
    }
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
    for (c, col) in r.chunks_exact_mut(m).enumerate() {
        for (a, x) in col.iter_mut().enumerate() {
            *x = t[a * k + c];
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
        let n = 7;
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
        ltl_solve_transposed_rows(&l, 4, &parent, &mut y, 2);
        let mut g = vec![0.0; 4];
        gram_rows(&y, 4, 2, &mut g);
        let expect = b.transpose() * h.clone().cholesky().unwrap().inverse() * &b;
        assert!((nalgebra::DMatrix::from_column_slice(2, 2, &g) - expect).amax() < 1e-12);
        // H⁻¹ from the factor (the branches' subtrees [1, 3) and [3, 4))
        let mut inv = vec![0.0; 16];
        ltl_inverse_rows(&l, 4, &parent, &subtree_ends(&parent), &mut inv);
        let expect = h.clone().cholesky().unwrap().inverse();
        assert!((nalgebra::DMatrix::from_row_slice(4, 4, &inv) - expect).amax() < 1e-12);
    }
}
