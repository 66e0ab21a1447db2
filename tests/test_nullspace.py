"""The null-space basis of the per-pose paths: scipy's to the bit, and orthonormal."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from pinflex.linear.nullspace import null_space


def test_null_space_is_scipys_basis_bit_for_bit():
    """The basis is scipy's bit for bit and orthonormal to 1e-14, at full and deficient rank."""
    rng = np.random.default_rng(7)
    full = rng.standard_normal((18, 48))
    deficient = rng.standard_normal((5, 3)) @ rng.standard_normal((3, 9))  # rank 3
    for a in (full, deficient):
        basis = null_space(a)
        np.testing.assert_array_equal(basis, scipy.linalg.null_space(a))
        assert np.max(np.abs(a @ basis)) < 1e-13
        np.testing.assert_allclose(basis.T @ basis, np.eye(basis.shape[1]), atol=1e-14)
    assert null_space(deficient).shape == (9, 6)


def test_no_rows_have_the_whole_space_as_null_space():
    """A matrix without rows has the identity as null-space basis."""
    np.testing.assert_array_equal(null_space(np.zeros((0, 4))), np.eye(4))
