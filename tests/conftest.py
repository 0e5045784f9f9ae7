import pytest
import torch


@pytest.fixture(autouse=True)
def one_torch_thread():
    """Tests run on one thread, so that timings and seeded results are those of CI."""
    torch.set_num_threads(1)


TINY = {"net_arch": [32], "features_extractor_kwargs": {"embed_dim": 16, "n_heads": 2, "hops": 2}}
