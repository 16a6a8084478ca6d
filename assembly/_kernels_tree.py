"""Numba kernels of the segment-tree evaluation of near patch pairs with long loops (``assembly._tree``).

Private: arrays in, arrays out, no validation. ``_proxy_weights`` builds every node's proxy points
and weights (one thread per node, each writing its own slice); ``_tree_pairs_3d`` evaluates each
patch pair by a dual traversal of the two patches' trees, one thread per pair with a fixed
traversal order, so the result is bitwise the same for any number of threads.
"""

import math

import numpy as np
from numba import njit, prange

from assembly._kernels_boundary import _points_needed, _segment_pair, _tensor_block
from assembly._kernels_multipole import _tensor_points


@njit(cache=True, error_model="numpy")
def _leaf_points(starts, vectors, k0, k1, n, nodes, weights, x, y, z, u, v, w):
    """Gauss points (n per segment) of segments k0..k1−1 and w·dl at them, into x..w; returns the count."""
    q = 0
    for k in range(k0, k1):
        for g in range(n):
            t = nodes[n - 1, g]
            c = weights[n - 1, g]
            x[q] = starts[k, 0] + t * vectors[k, 0]
            y[q] = starts[k, 1] + t * vectors[k, 1]
            z[q] = starts[k, 2] + t * vectors[k, 2]
            u[q] = c * vectors[k, 0]
            v[q] = c * vectors[k, 1]
            w[q] = c * vectors[k, 2]
            q += 1
    return q


@njit(cache=True, error_model="numpy")
def _lagrange(xi, points, n, out):
    """out[a] = Π_{b ≠ a} (ξ − t_b)/(t_a − t_b) for the n points t = points[:n] (out[0] = 1 if n = 1)."""
    for a in range(n):
        value = 1.0
        for b in range(n):
            if b != a:
                value *= (xi - points[b]) / (points[a] - points[b])
        out[a] = value


@njit(parallel=True, cache=True, error_model="numpy")
def _proxy_weights(starts, vectors, node_start, node_stop, center, axes, half, n_axis, proxy_offset, proxy_count,
                   cheb, gl_nodes, gl_weights, total):
    """Proxy points y_g and weights W_g = Σ_segments ∫₀¹ ℓ_g(x(u)) du · vector of every node with proxies.

    Parameters
    ----------
    starts, vectors : (m, 3) float64
    node_start, node_stop : (N,) int64
    center : (N, 3) float64
    axes : (N, 3, 3) float64
        Rows are the box axes.
    half : (N, 3) float64
    n_axis : (N, 3) int64
        Chebyshev points per axis; the proxy grid is their tensor product (axis 2 fastest).
    proxy_offset, proxy_count : (N,) int64
        Slice of each node in the output (count 0: no proxies).
    cheb : (K, K) float64
        Row n − 1: the n Chebyshev points on [−1, 1].
    gl_nodes, gl_weights : (G, G) float64
        Gauss–Legendre rules on [0, 1] (row n − 1: n points); the rule used on a segment has
        ceil((Σ_k (n_k − 1) + 1)/2) points, exact for the degree of ℓ_g along it.
    total : int
        Σ proxy_count.

    Returns
    -------
    px, py, pz, wx, wy, wz : (total,) float64
    """
    px = np.zeros(total)
    py = np.zeros(total)
    pz = np.zeros(total)
    wx = np.zeros(total)
    wy = np.zeros(total)
    wz = np.zeros(total)
    K = cheb.shape[0]
    for node in prange(node_start.shape[0]):
        if proxy_count[node] == 0:
            continue
        n0 = n_axis[node, 0]
        n1 = n_axis[node, 1]
        n2 = n_axis[node, 2]
        base = proxy_offset[node]
        for a in range(n0):
            for b in range(n1):
                for c in range(n2):
                    g = base + (a * n1 + b) * n2 + c
                    t0 = half[node, 0] * cheb[n0 - 1, a]
                    t1 = half[node, 1] * cheb[n1 - 1, b]
                    t2 = half[node, 2] * cheb[n2 - 1, c]
                    px[g] = center[node, 0] + t0 * axes[node, 0, 0] + t1 * axes[node, 1, 0] + t2 * axes[node, 2, 0]
                    py[g] = center[node, 1] + t0 * axes[node, 0, 1] + t1 * axes[node, 1, 1] + t2 * axes[node, 2, 1]
                    pz[g] = center[node, 2] + t0 * axes[node, 0, 2] + t1 * axes[node, 1, 2] + t2 * axes[node, 2, 2]
        n_gauss = (n0 + n1 + n2 - 3 + 2) // 2
        l0 = np.empty(K)
        l1 = np.empty(K)
        l2 = np.empty(K)
        xi = np.empty(3)
        for k in range(node_start[node], node_stop[node]):
            for q in range(n_gauss):
                u = gl_nodes[n_gauss - 1, q]
                w = gl_weights[n_gauss - 1, q]
                for d in range(3):
                    rel = 0.0
                    for e in range(3):
                        rel += (starts[k, e] + u * vectors[k, e] - center[node, e]) * axes[node, d, e]
                    xi[d] = rel / half[node, d] if half[node, d] > 0.0 else 0.0
                _lagrange(xi[0], cheb[n0 - 1], n0, l0)
                _lagrange(xi[1], cheb[n1 - 1], n1, l1)
                _lagrange(xi[2], cheb[n2 - 1], n2, l2)
                for a in range(n0):
                    for b in range(n1):
                        lab = w * l0[a] * l1[b]
                        for c in range(n2):
                            g = base + (a * n1 + b) * n2 + c
                            value = lab * l2[c]
                            wx[g] += value * vectors[k, 0]
                            wy[g] += value * vectors[k, 1]
                            wz[g] += value * vectors[k, 2]
    return px, py, pz, wx, wy, wz


@njit(cache=True, error_model="numpy")
def _interpolation_error(half, n_axis, node, s):
    """Σ_k e_k Π_{j≠k} Λ(n_j): a node's tensor interpolation bound (``assembly._tree.interpolation_error``).

    e_k = 4ρ_k^(1−n_k)/(ρ_k − 1) (degree n_k − 1), ρ_k = δ_k + sqrt(δ_k² + 1), δ_k = s/(2 h_k); Λ(n) = 1 + (2/π) ln n.
    """
    lam0 = 1.0 + (2.0 / math.pi) * math.log(float(n_axis[node, 0]))
    lam1 = 1.0 + (2.0 / math.pi) * math.log(float(n_axis[node, 1]))
    lam2 = 1.0 + (2.0 / math.pi) * math.log(float(n_axis[node, 2]))
    total = 0.0
    for k in range(3):
        h = half[node, k]
        if h > 0.0:
            delta = s / (2.0 * h)
            rho = delta + math.sqrt(delta * delta + 1.0)
            others = lam1 * lam2 if k == 0 else (lam0 * lam2 if k == 1 else lam0 * lam1)
            total += others * 4.0 * rho ** (1.0 - float(n_axis[node, k])) / (rho - 1.0)
    return total


@njit(parallel=True, cache=True, error_model="numpy")
def _tree_pairs_3d(pair_first, pair_second, order, top, node_start, node_stop, child0, child1, center, radius,
                   half, length, longest, box_lo, box_hi, n_axis, proxy_offset, proxy_count, px, py, pz, wx, wy, wz, patch_center,
                   patch_radius, starts, vectors, lengths, eps2, tol2, far_tol, max_block, nodes, weights,
                   rho_thresholds, eta, max_depth):
    """∫∫ dl·dl′/sqrt(r² + ε²) (without 1/4π) and the coincident length of each patch pair, by dual tree traversal.

    A node pair (A, B) is evaluated through the proxies when both nodes have them, their bounding
    balls are a distance D > 0 apart and the estimated error (``assembly._tree``) is within the
    budget (and cheaper than a tensor block). Otherwise a pair of nodes of at most ``max_block``
    segments with D ≥ eta × its longest segment is one tensor Gauss block (n points per segment, the count
    ``_points_needed`` gives for sqrt(D² + ε²) and the longest segment: at least what the per-pair
    kernel would take for each segment pair, as in ``_far_blocks``), and any other leaf pair goes
    to ``_segment_pair`` segment by segment (l ≥ k within one leaf); other pairs split the node
    with the larger ball (the non-leaf one). For i = j a node
    pair (A, A) splits into (c0, c0), (c1, c1) and (c0, c1) counted twice.

    Parameters
    ----------
    pair_first, pair_second : (P,) int64
        Patch pairs, first ≤ second.
    order : (P,) int64
        Order in which the parallel loop takes them.
    top : (n,) int64
        Root node of each patch.
    node_start ... proxy_count : per node (see ``SegmentTree``)
    px, py, pz, wx, wy, wz : (G,) float64
        Proxy points and weights.
    patch_center, patch_radius : (n, 3), (n,) float64
        For the entry scale a_i a_j / s_ij³ of the budget.
    starts, vectors, lengths : segments, sorted by patch
    far_tol : float
    longest : (N,) float64
        Longest segment of each node.
    box_lo, box_hi : (N, 3) float64
        Axis-aligned boxes: their distance bounds every segment distance of a tensor block.
    max_block : int
        Nodes of at most this many segments may be evaluated as one tensor Gauss block.
    nodes, weights, rho_thresholds, eta, max_depth : as for ``_segment_pair``.

    Returns
    -------
    value, shared : (P,) float64
    counts : (P, 3) int64
        Proxy node pairs, proxy kernel evaluations, segment pairs in tensor leaf blocks and one by one.
    """
    n_pairs = pair_first.shape[0]
    value = np.zeros(n_pairs)
    shared = np.zeros(n_pairs)
    counts = np.zeros((n_pairs, 4), dtype=np.int64)
    order_max = nodes.shape[0]
    room = max(1, max_block * order_max)
    for r in prange(n_pairs):
        p = order[r]
        i = pair_first[p]
        j = pair_second[p]
        stack_lo = np.empty(max_depth + 2)
        stack_hi = np.empty(max_depth + 2)
        stack_depth = np.empty(max_depth + 2, dtype=np.int64)
        stack_a = np.empty(1024, dtype=np.int64)
        stack_b = np.empty(1024, dtype=np.int64)
        stack_f = np.empty(1024)
        ax = np.empty(room)
        ay = np.empty(room)
        az = np.empty(room)
        au = np.empty(room)
        av = np.empty(room)
        aw = np.empty(room)
        bx = np.empty(room)
        by = np.empty(room)
        bz = np.empty(room)
        bu = np.empty(room)
        bv = np.empty(room)
        bw = np.empty(room)
        if i == j:
            scale = math.inf
        else:
            dx = patch_center[i, 0] - patch_center[j, 0]
            dy = patch_center[i, 1] - patch_center[j, 1]
            dz = patch_center[i, 2] - patch_center[j, 2]
            s2 = dx * dx + dy * dy + dz * dz + eps2
            scale = patch_radius[i] * patch_radius[j] / (s2 * math.sqrt(s2))
        total = 0.0
        overlap_total = 0.0
        n_proxy = 0
        n_proxy_eval = 0
        n_direct = 0
        n_block_pairs = 0
        top_stack = 0
        stack_a[0] = top[i]
        stack_b[0] = top[j]
        stack_f[0] = 1.0
        while top_stack >= 0:
            A = stack_a[top_stack]
            B = stack_b[top_stack]
            factor = stack_f[top_stack]
            top_stack -= 1
            leaf_a = child0[A] < 0
            leaf_b = child0[B] < 0
            if A == B:  # one node of patch i = j with itself
                if leaf_a:
                    for k in range(node_start[A], node_stop[A]):
                        for l in range(k, node_stop[A]):
                            v, sh, c = _segment_pair(k, l, starts, vectors, lengths, eps2, tol2, nodes, weights,
                                                     rho_thresholds, eta, max_depth, stack_lo, stack_hi, stack_depth)
                            if l != k:
                                v *= 2.0
                                sh *= 2.0
                            total += v
                            overlap_total += sh
                            n_direct += 1
                    continue
                c0 = child0[A]
                c1 = child1[A]
                if c1 < 0:
                    top_stack += 1
                    stack_a[top_stack] = c0
                    stack_b[top_stack] = c0
                    stack_f[top_stack] = 1.0
                    continue
                top_stack += 1
                stack_a[top_stack] = c0
                stack_b[top_stack] = c1
                stack_f[top_stack] = 2.0
                top_stack += 1
                stack_a[top_stack] = c1
                stack_b[top_stack] = c1
                stack_f[top_stack] = 1.0
                top_stack += 1
                stack_a[top_stack] = c0
                stack_b[top_stack] = c0
                stack_f[top_stack] = 1.0
                continue
            ex = center[A, 0] - center[B, 0]
            ey = center[A, 1] - center[B, 1]
            ez = center[A, 2] - center[B, 2]
            dc = math.sqrt(ex * ex + ey * ey + ez * ez)
            gap = dc - radius[A] - radius[B]
            s = math.sqrt(max(gap, 0.0) ** 2 + eps2)
            size_a = node_stop[A] - node_start[A]
            size_b = node_stop[B] - node_start[B]
            n_block = 0
            if size_a <= max_block and size_b <= max_block:
                box2 = 0.0
                for d in range(3):
                    sep = max(0.0, box_lo[A, d] - box_hi[B, d], box_lo[B, d] - box_hi[A, d])
                    box2 += sep * sep
                span = max(longest[A], longest[B])
                s_box = math.sqrt(box2 + eps2)
                if box2 > 0.0 and s_box >= eta * span:
                    n_block = _points_needed(2.0 * s_box / span, rho_thresholds)
                    # fewer points if the far tensor rule's bound, L_A L_B ρ_B^(−2n−½)/s, meets the budget
                    delta = 2.0 * s_box / span
                    rho_b = delta + math.sqrt(delta * delta + 1.0)
                    far_box = dc + radius[A] + radius[B]
                    budget_box = far_tol * min(1.0 / math.sqrt(far_box * far_box + eps2), scale)
                    n_far = _tensor_points(rho_b, budget_box * s_box * math.sqrt(rho_b), n_block)
                    if n_far > 0:
                        n_block = n_far
            if gap > 0.0 and proxy_count[A] > 0 and proxy_count[B] > 0:
                far = dc + radius[A] + radius[B]
                s_far = math.sqrt(far * far + eps2)
                error = (2.0 / s) * (_interpolation_error(half, n_axis, A, s) + _interpolation_error(half, n_axis, B, s))
                budget = far_tol * min(1.0 / s_far, scale)
                cheap = n_block == 0 or proxy_count[A] * proxy_count[B] <= n_block * n_block * size_a * size_b
                if error <= budget and cheap:
                    a0 = proxy_offset[A]
                    a1 = a0 + proxy_count[A]
                    b0 = proxy_offset[B]
                    b1 = b0 + proxy_count[B]
                    total += factor * _tensor_block(px[a0:a1], py[a0:a1], pz[a0:a1], wx[a0:a1], wy[a0:a1],
                                                    wz[a0:a1], px[b0:b1], py[b0:b1], pz[b0:b1], wx[b0:b1],
                                                    wy[b0:b1], wz[b0:b1], eps2)
                    n_proxy += 1
                    n_proxy_eval += (a1 - a0) * (b1 - b0)
                    continue
            if n_block > 0:
                na = _leaf_points(starts, vectors, node_start[A], node_stop[A], n_block, nodes, weights,
                                  ax, ay, az, au, av, aw)
                nb = _leaf_points(starts, vectors, node_start[B], node_stop[B], n_block, nodes, weights,
                                  bx, by, bz, bu, bv, bw)
                total += factor * _tensor_block(ax[:na], ay[:na], az[:na], au[:na], av[:na], aw[:na],
                                                bx[:nb], by[:nb], bz[:nb], bu[:nb], bv[:nb], bw[:nb], eps2)
                n_block_pairs += size_a * size_b
                continue
            if leaf_a and leaf_b:
                for k in range(node_start[A], node_stop[A]):
                    for l in range(node_start[B], node_stop[B]):
                        v, sh, c = _segment_pair(k, l, starts, vectors, lengths, eps2, tol2, nodes, weights,
                                                 rho_thresholds, eta, max_depth, stack_lo, stack_hi, stack_depth)
                        total += factor * v
                        overlap_total += factor * sh
                        n_direct += 1
                continue
            split_a = not leaf_a and (leaf_b or radius[A] >= radius[B])
            X = A if split_a else B
            for child in (child1[X], child0[X]):
                if child < 0:
                    continue
                top_stack += 1
                stack_a[top_stack] = child if split_a else A
                stack_b[top_stack] = B if split_a else child
                stack_f[top_stack] = factor
        value[p] = total
        shared[p] = overlap_total
        counts[p, 0] = n_proxy
        counts[p, 1] = n_proxy_eval
        counts[p, 2] = n_block_pairs
        counts[p, 3] = n_direct
    return value, shared, counts
