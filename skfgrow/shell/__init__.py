"""The triangular solid-shell element: geometry, quadrature, material, forms and kernels."""
