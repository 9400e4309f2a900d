"""skfgrow.blocks.block_ranges: the block loop shared by the blocked kernels."""
import pytest

from skfgrow.blocks import block_ranges


@pytest.mark.parametrize("n, size", [(0, 4), (1, 4), (4, 4), (5, 4), (8193, 2048), (7, 1)])
def test_blocks_cover_the_range_once_in_order(n, size):
    blocks = list(block_ranges(n, size))
    # consecutive, each of `size` but the last, together exactly range(n)
    assert [i for a, b in blocks for i in range(a, b)] == list(range(n))
    assert all(b - a == size for a, b in blocks[:-1])
    assert len(blocks) == -(-n // size)
    if blocks:
        assert 1 <= blocks[-1][1] - blocks[-1][0] <= size


@pytest.mark.parametrize("size", [0, -3])
def test_block_size_must_be_positive(size):
    with pytest.raises(ValueError, match="block size must be >= 1"):
        list(block_ranges(10, size))
