"""HGATSAC: soft actor-critic for parameter-shared teams with hierarchical graph attention (MAHGAC).

Li et al., "Multi-Agent Hierarchical Graph Attention Actor-Critic Reinforcement Learning",
Entropy 2025, 27(1), 4. The update is the paper's joint one (section 4.3, Algorithm 1): a batch
of whole teams, the critic loss summed over agents with targets

    y_i = r_i + gamma (1 - d) (min_k Qbar_k,i(o', a') - alpha log pi(a'_i | o'_i)),  a' ~ pi(o')

and the actor loss with every agent's action drawn from the current policy.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch
from pettingzoo import ParallelEnv
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update

from sb3_hgat.buffers import MultiAgentReplayBuffer
from sb3_hgat.policies import HGATActor, HGATPolicy, TeamCritic, soft_update
from sb3_hgat.team import TeamAlgorithm, as_team_vec_env


class HGATSAC(TeamAlgorithm, SAC):
    """Multi-agent hierarchical graph attention soft actor-critic (MAHGAC, Li et al., Entropy 2025).

    SB3's SAC, with one policy shared by every agent of a team: an HGAT actor that reads only its
    own observation, a centralised attention critic over the team, and a replay buffer that
    samples whole teams. The arguments are SAC's; defaults follow the paper except where noted.

    :param policy: ``"MlpPolicy"`` (:class:`HGATPolicy`) or a policy class.
    :param env: a team VecEnv (``sb3_hgat.make_vec_env``) or a PettingZoo parallel MPE2 env.
    :param learning_rate: Adam learning rate (paper: 1e-3).
    :param buffer_size: replay size in agent-steps (paper: 1e6).
    :param learning_starts: agent-steps of random actions before learning starts.
    :param batch_size: agent rows per gradient step; a batch holds ``batch_size // n_agents``
        whole teams (paper: 1024; counted in rows so that an update costs the same at any N).
    :param tau: soft target update coefficient.
    :param gamma: discount factor (0.95, the usual MPE value).
    :param train_freq: update every this many VecEnv steps.
    :param gradient_steps: gradient steps per update. With the defaults (1 and 1) and 8 games, a
        game gets about 3 updates per 25-step episode, near the paper's 4.
    :param action_noise: extra exploration noise (SAC rarely needs it).
    :param replay_buffer_class: must sample whole teams; :class:`MultiAgentReplayBuffer` by default.
    :param replay_buffer_kwargs: extra arguments for the replay buffer.
    :param optimize_memory_usage: not supported by the team buffer (refused with an error).
    :param n_steps: n-step returns are not supported (must be 1).
    :param ent_coef: entropy coefficient alpha, ``"auto"`` to learn it.
    :param target_update_interval: gradient steps between target updates.
    :param target_entropy: target entropy for the learned alpha (``"auto"``: -action_dim).
    :param use_sde: generalised state-dependent exploration.
    :param sde_sample_freq: resample the gSDE noise every n steps (-1: per rollout).
    :param use_sde_at_warmup: gSDE instead of uniform sampling before learning starts.
    :param stats_window_size: episodes averaged in the rollout logs.
    :param tensorboard_log: TensorBoard log folder.
    :param policy_kwargs: arguments for :class:`HGATPolicy` (``critic``, ``features_extractor_kwargs``...).
    :param verbose: 0 silent, 1 info, 2 debug.
    :param seed: seed for torch, numpy, the action space and the env's first reset.
    :param device: torch device.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": HGATPolicy}
    # the policy settings a variant (sb3_hgat.baselines) changes; the user's policy_kwargs override them
    default_policy_kwargs: ClassVar[dict[str, Any]] = {}
    policy: HGATPolicy
    # what HGATPolicy builds, where SAC types its own (its critic is SB3's ContinuousCritic)
    actor: HGATActor
    critic: TeamCritic  # type: ignore[assignment]
    critic_target: TeamCritic  # type: ignore[assignment]
    replay_buffer: MultiAgentReplayBuffer

    def __init__(
        self,
        policy: str | type[HGATPolicy],
        env: GymEnv | ParallelEnv | str | None,
        learning_rate: float | Schedule = 1e-3,
        buffer_size: int = 1_000_000,
        learning_starts: int = 1_000,
        batch_size: int = 1024,
        tau: float = 0.005,
        gamma: float = 0.95,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        action_noise: ActionNoise | None = None,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        n_steps: int = 1,
        ent_coef: str | float = "auto",
        target_update_interval: int = 1,
        target_entropy: str | float = "auto",
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        use_sde_at_warmup: bool = False,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: torch.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        if optimize_memory_usage:
            raise ValueError("HGATSAC's team replay buffer does not support optimize_memory_usage=True")
        if n_steps != 1:
            raise ValueError(f"HGATSAC does not support n-step returns (n_steps={n_steps}); use n_steps=1")
        if isinstance(env, str):
            raise TypeError(
                f"HGATSAC cannot build a team env from the id {env!r}: pass sb3_hgat.make_vec_env({env!r}, ...) "
                "or a PettingZoo parallel env"
            )
        if env is not None:
            env = as_team_vec_env(env)
        policy_kwargs = {**self.default_policy_kwargs, **(policy_kwargs or {})}
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=action_noise,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=replay_buffer_kwargs,
            optimize_memory_usage=optimize_memory_usage,
            ent_coef=ent_coef,
            target_update_interval=target_update_interval,
            target_entropy=target_entropy,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            use_sde_at_warmup=use_sde_at_warmup,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=_init_setup_model,
        )

    def _setup_model(self) -> None:
        super()._setup_model()
        # how the modules that read whole teams (the communicating actor, DGN) split rows into teams
        for module in self.policy.modules():
            if "n_agents" in vars(module):
                setattr(module, "n_agents", self.n_agents)  # noqa: B010 (a plain attribute, not a submodule)

    def train(self, gradient_steps: int, batch_size: int = 1024) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)

        shared_encoder = self.policy.share_features_extractor
        ent_coef_losses, ent_coefs, actor_losses, critic_losses = [], [], [], []
        for gradient_step in range(gradient_steps):
            # a batch of whole teams: every tensor is (B, N, ...)
            batch = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            obs, next_obs = batch.observations, batch.next_observations
            n_teams, n_agents = obs.shape[:2]
            if self.use_sde:
                self.actor.reset_noise()

            # e_i = HGAT(o_i), one embedding of o for the twin Q heads (and the actor, when shared)
            embeddings = self.critic.embed(obs)
            with torch.no_grad():
                next_embeddings = self.critic_target.embed(next_obs)
            if shared_encoder:
                # the actor reads the critic-trained encoder detached; the target critic reads it
                # too (DrQ-v2), so one pass over o' serves the next actions and the targets
                actor_features, next_actor_features = embeddings.detach(), next_embeddings
            else:
                actor_features = self.actor_embed(obs)
                with torch.no_grad():
                    next_actor_features = self.actor_embed(next_obs)

            # a_i ~ pi(. | o_i) for every agent, from its own observation only
            actions_pi, log_prob = self.actor.action_log_prob_from_features(actor_features, obs)
            log_prob = log_prob.view(n_teams, n_agents, 1)

            if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                ent_coef = torch.exp(self.log_ent_coef.detach())
                ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
                ent_coef_losses.append(ent_coef_loss.detach())
                self.ent_coef_optimizer.zero_grad()
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()
            else:
                ent_coef = self.ent_coef_tensor
            ent_coefs.append(ent_coef)

            with torch.no_grad():
                # y_i = r_i + gamma (1 - d) (min_k Qbar_k,i(o', a') - alpha log pi(a'_i | o'_i))
                next_actions, next_log_prob = self.actor.action_log_prob_from_features(next_actor_features, next_obs)
                next_q = torch.stack(self.critic_target.q_values(next_embeddings, next_actions)).min(dim=0).values
                next_q = next_q - ent_coef * next_log_prob.view(n_teams, n_agents, 1)
                target_q = batch.rewards + (1 - batch.dones) * self.gamma * next_q

            # L_Q = sum_i E[(Q_i(o, a) - y_i)^2]
            current_q = self.critic.q_values(embeddings, batch.actions)
            critic_loss = 0.5 * sum(((q - target_q) ** 2).mean(0).sum() for q in current_q)
            critic_losses.append(critic_loss.detach())
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()

            # J_pi = sum_i E[alpha log pi(a_i | o_i) - min_k Q_k,i(o, a)], a ~ pi for every agent.
            # The critic's updated heads run on the embedding computed above (detached): one HGAT
            # pass of the critic per update instead of two; their gradients reach a_i only.
            with self.critic.frozen_heads():
                q_pi = torch.min(torch.stack(self.critic.q_values(embeddings.detach(), actions_pi)), dim=0).values
            actor_loss = (ent_coef * log_prob - q_pi).mean(0).sum()
            actor_losses.append(actor_loss.detach())
            self.actor.optimizer.zero_grad()
            actor_loss.backward()
            self.actor.optimizer.step()
            self.policy.update_actor_average()

            if gradient_step % self.target_update_interval == 0:
                soft_update(*self.policy.target_parameters(), self.tau)
                # SB3's copy for batch-norm statistics: their integer counters are no input for lerp
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

        # one device-to-host copy per call, none per gradient step (it would stall a GPU)
        losses = torch.stack([torch.stack(critic_losses), torch.stack(actor_losses)]).cpu().numpy()
        bad = np.flatnonzero(~np.isfinite(losses).all(0))
        if bad.size:
            step = bad[0]
            raise FloatingPointError(
                f"HGATSAC diverged at update {self._n_updates + step}: critic loss {losses[0, step]}, "
                f"actor loss {losses[1, step]}; lower the learning rate or normalise rewards "
                "(VecNormalize(env, norm_obs=False), or sb3_hgat.GraphVecNormalize(env) for observations too)"
            )
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", torch.stack(ent_coefs).mean().item())
        self.logger.record("train/actor_loss", float(losses[1].mean()))
        self.logger.record("train/critic_loss", float(losses[0].mean()))
        if ent_coef_losses:
            self.logger.record("train/ent_coef_loss", torch.stack(ent_coef_losses).mean().item())

    def actor_embed(self, observations: torch.Tensor) -> torch.Tensor:
        """Team observations (B, N, D) -> the actor's own embeddings (B, N, E) (unshared encoder)."""
        features = self.actor.extract_features(observations.flatten(0, 1), self.actor.features_extractor)
        return features.view(*observations.shape[:2], -1)
