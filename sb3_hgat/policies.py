"""HGATPolicy: SB3's squashed-Gaussian actor on HGAT features and a team critic.

The actor is decentralised: it reads only its own observation. By default actor, critic and
target critic share one HGAT encoder (the paper's Figure 1), trained by the critic's loss only;
the actor reads its embeddings detached and the target critic has target Q heads on it, as in
DrQ-v2. An update then makes two HGAT passes (o with a gradient, o' without) instead of four.
The critic takes the whole team, observations ``(B, N, D)`` and actions ``(B, N, A)``, and
returns per-agent Q values ``(B, N, 1)``:

- ``critic="central"`` (the paper's, MAAC-style): Q_i(o, a) = f(g(e_i, a_i), x_i), where e_i is the
  HGAT embedding of o_i and x_i is what g(e_i, a_i) gathers by attention over its teammates'
  g(e_j, a_j), j != i; so every agent's value sees the whole team.
- ``critic="two_stage"``: the same, with G2ANet's two-stage attention over teammates
  (:class:`sb3_hgat.team_attention.TwoStageAttention`).
- ``critic="local"``: Q_i(o_i, a_i) on HGAT features, SB3's per-agent critic (an ablation).

The twin Q heads share one embedding of the observations, computed once per call, and run as
one batched computation (stacked weights).

Deterministic actions come from a Polyak-averaged copy of the actor (``actor_averaging``), which
swings less between evaluations than the trained one; exploration and the updates use the trained
actor.

With ``communication_hops=K > 0`` the actor is the paper's communicating one (its section 5, after
Agarwal et al.): the HGAT embeddings h_i of a team's agents exchange K rounds of messages before
the action heads read each agent's own h_i (:class:`sb3_hgat.team_attention.TeamCommunication`). The actor then reads
whole teams, in the VecEnv's slot order; a lone agent's observation gets no messages.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, Actor, SACPolicy
from torch import nn
from torch.distributions import Normal

from sb3_hgat.extractors import HGATExtractor
from sb3_hgat.team_attention import TeamAttention, TeamCommunication, TwoStageAttention, stacked_mlp
from sb3_hgat.vec_env import team_shape

CRITICS = ("central", "two_stage", "local")


def soft_update(params: Iterable[torch.Tensor], targets: Iterable[torch.Tensor], tau: float) -> None:
    """targets <- (1 - tau) targets + tau params, as SB3's ``polyak_update``, in one fused op
    for all tensors instead of three per tensor: about 1 ms less per HGATSAC update at the main
    job's sizes, where the averaged actor and the target heads track 42 tensors."""
    params, targets = list(params), list(targets)
    if len(params) != len(targets):
        raise ValueError(f"soft_update got {len(params)} parameters for {len(targets)} targets")
    if params:
        with torch.no_grad():
            torch._foreach_lerp_(targets, params, tau)


class HGATActor(Actor):
    """SB3's actor whose heads also run on embeddings computed elsewhere (the shared encoder's),
    and, with ``communication_hops > 0``, on embeddings after messages among teammates.

    Observations reach it as rows, whole teams of ``n_agents`` one after the other (the VecEnv's
    slot order and the replay buffer's), or one agent alone (no messages)."""

    def __init__(
        self,
        *args: Any,
        communication_hops: int = 0,
        communication_heads: int = 4,
        communication_radius: float | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(*args, **kwargs)
        if communication_hops < 0:
            raise ValueError(f"communication_hops must be >= 0, got {communication_hops}")
        self.communication = (
            TeamCommunication(self.features_dim, communication_heads, communication_hops, communication_radius)
            if communication_hops
            else None
        )
        self.n_agents = 1  # the team size: HGATSAC sets it from its env

    def get_action_dist_params(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
        features = self.extract_features(obs, self.features_extractor)
        if self.communication is None:
            return self.dist_params(features)
        teams = team_shape(features.shape[0], self.n_agents, "the communicating actor")
        h = self.communicate(features.view(*teams, -1), obs.view(*teams, -1))
        return self.dist_params(h.flatten(0, 1))

    def communicate(self, features: torch.Tensor, observations: torch.Tensor) -> torch.Tensor:
        """Team embeddings (B, N, E) of team observations (B, N, D) -> after the message rounds
        (unchanged without communication)."""
        if self.communication is None:
            return features
        return self.communication(features, observations[..., :2])

    def dist_params(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
        """Embeddings -> mean, log std and extra arguments of the action distribution (SB3's maths)."""
        latent_pi = self.latent_pi(features)
        mean_actions = self.mu(latent_pi)
        if self.use_sde:
            return mean_actions, self.log_std, {"latent_sde": latent_pi}
        return mean_actions, torch.clamp(self.log_std(latent_pi), LOG_STD_MIN, LOG_STD_MAX), {}

    def action_log_prob_from_features(
        self, features: torch.Tensor, observations: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Team embeddings (B, N, E) of team observations (B, N, D) -> a ~ pi(. | embedding, messages)
        (B, N, A) and its log-probability (B, N)."""
        features = self.communicate(features, observations)
        lead = features.shape[:-1]
        # SB3's distributions sum log-probabilities over dim 1, so they get (rows, E)
        mean_actions, log_std, kwargs = self.dist_params(features.reshape(-1, features.shape[-1]))
        if self.use_sde:
            actions, log_prob = self.action_dist.log_prob_from_params(mean_actions, log_std, **kwargs)
        else:
            # SB3's squashed Gaussian, with its Normal built unchecked: the argument checks read
            # values back to the host, which would stall a GPU at every gradient step
            dist = self.action_dist
            dist.distribution = Normal(mean_actions, log_std.exp(), validate_args=False)
            gaussian_actions = dist.distribution.rsample()
            actions = torch.tanh(gaussian_actions)
            log_prob = dist.log_prob(actions, gaussian_actions)
        return actions.view(*lead, -1), log_prob.view(lead)


class TeamCritic(BaseModel):
    """``n_critics`` Q heads over one embedding of the team's observations (see module docstring).

    Its loss always trains its features extractor, shared with the actor or not, so
    ``share_features_extractor`` (which SB3's policy passes to every critic) changes nothing here.
    """

    features_extractor: BaseFeaturesExtractor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 2,
        share_features_extractor: bool = True,
        critic: str = "central",
        critic_heads: int = 4,
    ) -> None:
        super().__init__(
            observation_space, action_space, features_extractor=features_extractor, normalize_images=normalize_images
        )
        self.central = critic in ("central", "two_stage")
        self.n_critics = n_critics
        head_in = features_dim + int(action_space.shape[0])
        if self.central:
            code_dim = features_dim
            # g of every critic in one matmul (they read the same input), then their attention
            self.encoder = nn.Sequential(nn.Linear(head_in, n_critics * code_dim), activation_fn())
            attention = TwoStageAttention if critic == "two_stage" else TeamAttention
            self.attention = attention(code_dim, critic_heads, n_critics)
            head_in = 2 * code_dim
        self.q_networks = stacked_mlp(n_critics, [head_in, *net_arch, 1], activation_fn)

    def embed(self, observations: torch.Tensor) -> torch.Tensor:
        """Team observations (B, N, D) -> embeddings (B, N, E), computed once for every Q head."""
        batch, n = observations.shape[:2]
        return self.extract_features(observations.flatten(0, 1), self.features_extractor).view(batch, n, -1)

    def q_values(self, embeddings: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Embeddings (B, N, E) and actions (B, N, A) -> one (B, N, 1) tensor per Q head."""
        pairs = torch.cat([embeddings, actions], dim=-1)
        batch, n, _ = pairs.shape
        if self.central:
            codes = self.encoder(pairs).view(batch, n, self.n_critics, -1).permute(2, 0, 1, 3)  # (K, B, N, C)
            heads_in = torch.cat([codes, self.attention(codes)], dim=-1).flatten(1, 2)  # (K, B N, 2C)
        else:
            heads_in = pairs.flatten(0, 1).expand(self.n_critics, -1, -1)
        return self.q_networks(heads_in).view(self.n_critics, batch, n, 1).unbind(0)

    def forward(self, observations: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, ...]:
        return self.q_values(self.embed(observations), actions)

    @contextmanager
    def frozen_heads(self) -> Iterator[None]:
        """Q heads whose weights take no gradient, for the actor's loss: it needs dQ/da only, and
        the heads' weight gradients, a third of their backward's products, would only be zeroed."""
        heads = vars(self).get("_head_parameters")
        if heads is None:
            names = self.named_parameters()
            heads = self._head_parameters = [p for name, p in names if not name.startswith("features_extractor.")]
        trained = [p for p in heads if p.requires_grad]
        for parameter in trained:
            parameter.requires_grad_(False)
        try:
            yield
        finally:
            for parameter in trained:
                parameter.requires_grad_(True)


class HGATPolicy(SACPolicy):
    """SAC policy for teams: an HGAT actor and a team critic (``"MlpPolicy"`` for :class:`HGATSAC`).

    Takes SACPolicy's arguments, with HGAT as the default features extractor, ``[128, 128]``
    networks (paper) and fused Adam. ``share_features_extractor`` defaults to True and means,
    unlike SB3's SAC (where the actor's loss trains a shared extractor), that the *critic's* loss
    trains the one encoder and the actor reads it detached; False gives the actor an HGAT of its
    own. Plus:

    :param critic: ``"central"`` (MAAC-style attention over teammates, the paper's), ``"two_stage"``
        (G2ANet's hard and soft attention) or ``"local"``.
    :param critic_heads: attention heads of the central critic.
    :param communication_hops: rounds of messages among teammates in the actor (paper: 3; 0: none).
    :param communication_heads: attention heads of the messages.
    :param communication_radius: agents hear teammates within this distance only (None: all).
    :param actor_averaging: Polyak coefficient of an averaged copy of the actor, its encoder
        included (``actor_average``), updated after every actor step; deterministic actions
        (``predict(deterministic=True)``, evaluation) come from it, exploration and the updates from
        the trained actor. The trained policy swings between evaluations; its average does less
        (benchmarks/results/ablations.md, "averaged actor"). Default 0.001, about the last thousand
        updates; None: no copy, deterministic actions from the trained actor.
    """

    actor: HGATActor
    critic: TeamCritic
    critic_target: TeamCritic

    def __init__(
        self,
        *args: Any,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        features_extractor_class: type[BaseFeaturesExtractor] = HGATExtractor,
        share_features_extractor: bool = True,
        critic: str = "central",
        critic_heads: int = 4,
        communication_hops: int = 0,
        communication_heads: int = 4,
        communication_radius: float | None = None,
        actor_averaging: float | None = 0.001,
        **kwargs: Any,
    ) -> None:
        if critic not in CRITICS:
            raise ValueError(f"critic must be one of {CRITICS}, got {critic!r}")
        if actor_averaging is not None and not 0.0 < actor_averaging <= 1.0:
            raise ValueError(
                f"actor_averaging is a Polyak coefficient in (0, 1] (e.g. 0.001), or None for no averaged actor; "
                f"got {actor_averaging}"
            )
        self.actor_averaging = actor_averaging
        self.critic_type = critic
        self.critic_heads = critic_heads
        self.communication = {
            "communication_hops": communication_hops,
            "communication_heads": communication_heads,
            "communication_radius": communication_radius,
        }
        if (
            kwargs.get("optimizer_kwargs") is None
            and kwargs.get("optimizer_class", torch.optim.Adam) is torch.optim.Adam
        ):
            kwargs["optimizer_kwargs"] = {"fused": True}  # one kernel for all parameters: 4x faster steps on CPU
        super().__init__(
            *args,
            net_arch=[128, 128] if net_arch is None else net_arch,
            features_extractor_class=features_extractor_class,
            share_features_extractor=share_features_extractor,
            **kwargs,
        )

    def _build(self, lr_schedule: Schedule) -> None:
        if self.share_features_extractor:
            self._build_shared(lr_schedule)
        else:
            super()._build(lr_schedule)
        self.actor_average: HGATActor | None = None
        if self.actor_averaging is not None:
            with torch.random.fork_rng(devices=[]):  # its random init is overwritten: leave the seed's stream as it was
                self.actor_average = self.make_actor()  # an encoder of its own: the average's, not the critic's
            self.actor_average.load_state_dict(self.actor.state_dict())
            self.actor_average.requires_grad_(False)
            self.actor_average.set_training_mode(False)

    def _build_shared(self, lr_schedule: Schedule) -> None:
        # the critic owns the encoder and its optimizer trains it; the actor's optimizer does not
        self.critic = self.make_critic()
        self.actor = self.make_actor(features_extractor=self.critic.features_extractor)
        heads = [p for name, p in self.actor.named_parameters() if not name.startswith("features_extractor.")]
        self.actor.optimizer = self.optimizer_class(heads, lr=lr_schedule(1), **self.optimizer_kwargs)
        self.critic.optimizer = self.optimizer_class(
            self.critic.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )
        # the target critic has target Q heads on the online encoder, as in DrQ-v2
        self.critic_target = self.make_critic(features_extractor=self.critic.features_extractor)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic_target.set_training_mode(False)

    def target_parameters(self) -> tuple[list[nn.Parameter], list[nn.Parameter]]:
        """The critic's parameters that soft target updates track, and their targets (a shared
        encoder has no target copy); listed once, as walking the modules each update costs."""
        pairs = vars(self).get("_target_pairs")
        if pairs is None:
            skip = "features_extractor." if self.share_features_extractor else None

            def tracked(critic: TeamCritic) -> list[nn.Parameter]:
                return [p for name, p in critic.named_parameters() if skip is None or not name.startswith(skip)]

            pairs = self._target_pairs = (tracked(self.critic), tracked(self.critic_target))
        return pairs

    def update_actor_average(self) -> None:
        """actor_average <- (1 - actor_averaging) actor_average + actor_averaging actor."""
        if self.actor_average is None:
            return
        pairs = vars(self).get("_average_pairs")
        if pairs is None:
            pairs = self._average_pairs = (list(self.actor.parameters()), list(self.actor_average.parameters()))
        soft_update(*pairs, self.actor_averaging)

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> torch.Tensor:
        actor = self.actor_average if deterministic and self.actor_average is not None else self.actor
        return actor(observation, deterministic)

    def load_state_dict(self, state_dict: dict[str, Any], strict: bool = True, assign: bool = False) -> Any:
        """A model saved without an averaged actor loads into a policy with one: it starts as the actor."""
        if self.actor_average is not None and not any(key.startswith("actor_average.") for key in state_dict):
            copied = {
                "actor_average." + key[len("actor.") :]: value
                for key, value in state_dict.items()
                if key.startswith("actor.")
            }
            state_dict = {**state_dict, **copied}
        return super().load_state_dict(state_dict, strict=strict, assign=assign)

    def set_training_mode(self, mode: bool) -> None:
        """SB3's (actor and critic in train or eval mode) as one flat loop over their modules.

        Every rollout step and every update switch the mode, and nn.Module.train's recursion and
        attribute checks cost 8 % of a training run; the flag is a plain attribute."""
        modules = vars(self).get("_flat_modules")
        if modules is None:
            modules = self._flat_modules = list({*self.actor.modules(), *self.critic.modules()})
        for module in modules:
            object.__setattr__(module, "training", mode)  # what nn.Module.train sets, without the checks
        self.training = mode

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> HGATActor:
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return HGATActor(**actor_kwargs, **self.communication).to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> TeamCritic:
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return TeamCritic(**critic_kwargs, critic=self.critic_type, critic_heads=self.critic_heads).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            share_features_extractor=self.share_features_extractor,
            critic=self.critic_type,
            critic_heads=self.critic_heads,
            actor_averaging=self.actor_averaging,
            **self.communication,
        )
        return data
