"""The paper's attention baselines as HGATSAC variants: the same SAC update on whole teams, team
replay buffer, evaluation and settings files, with the architecture each method is known for.

The originals differ in more than architecture (MAAC and G2ANet keep one network per agent, DGN
learns discrete Q values); here every method is parameter-shared SAC on MPE2's continuous
actions, so that a comparison measures the attention and nothing else (the paper's "identical
experimental and training settings"). MADDPG, which is no SAC, lives in :mod:`sb3_hgat.maddpg`.
"""

from __future__ import annotations

from typing import Any, ClassVar

from sb3_hgat.extractors import DGNExtractor, FlatExtractor
from sb3_hgat.hgat_sac import HGATSAC


class MAAC(HGATSAC):
    """MAAC (Iqbal & Sha, ICML 2019): an MLP actor on each agent's own observation and the
    attention critic, where each agent's (observation, action) encoding attends over its
    teammates' (4 heads). Kept: the critic's structure and its soft actor-critic update. Changed:
    one actor and one critic shared by all agents (MAAC's per-agent networks would not transfer
    across team sizes), MPE2's continuous actions instead of discrete ones."""

    default_policy_kwargs: ClassVar[dict[str, Any]] = {
        "features_extractor_class": FlatExtractor,
        "share_features_extractor": False,
        "critic": "central",
    }


class DGN(HGATSAC):
    """DGN (Jiang et al., ICLR 2020): each agent encodes its own observation, then two relation
    kernels (multi-head dot-product attention) convolve over the latent features of itself and its
    k nearest teammates, each layer over the layer before, so the receptive field grows a hop a
    layer; the encoding and both layers' outputs, concatenated, feed the per-agent heads
    (:class:`sb3_hgat.extractors.DGNExtractor`). Kept: the convolution over teammates, its
    neighbourhood (k = 3), the concatenated read-out, one network shared by all agents, Q_i on
    agent i's convolved features. Changed: a SAC actor and critic on those features (the encoder
    and kernels trained by the critic's loss, as HGATSAC's encoder) instead of discrete Q-learning,
    for MPE2's continuous actions; the encoder attends over the observation's entities instead of
    an MLP on it, so that the weights do not depend on the team size. Left out: the temporal
    relation regularisation (DGN's optional KL term between consecutive steps' attention)."""

    default_policy_kwargs: ClassVar[dict[str, Any]] = {"features_extractor_class": DGNExtractor, "critic": "local"}


class G2ANet(HGATSAC):
    """G2ANet (Liu et al., AAAI 2020), in the actor-critic form its paper builds on MAAC: an MLP
    actor on each agent's own observation and a critic whose attention over teammates has two
    stages, a hard Gumbel-softmax gate per pair then soft attention over the kept ones
    (:class:`sb3_hgat.policies.TwoStageAttention`). Changed: the gate reads each pair with an MLP
    instead of a Bi-LSTM over the team (order-free, any team size); shared networks; continuous
    actions."""

    default_policy_kwargs: ClassVar[dict[str, Any]] = {
        "features_extractor_class": FlatExtractor,
        "share_features_extractor": False,
        "critic": "two_stage",
    }
