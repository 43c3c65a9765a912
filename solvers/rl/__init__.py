"""RL-PPO pointer-network solver (the paper's §4): an actor-critic pointer network in torch.

Modules, one concept each:

* ``config``: ``PPOConfig``, every hyper-parameter with its default.
* ``features``: node inputs (normalised x, y, one-hot shape, sin/cos heading, closed flag),
  the canonical input order and the 90° lattice rotations.
* ``policy``: the pointer network (LSTM encoder, LSTM decoder, glimpse, pointer) and the
  critic b(O).
* ``ppo``: rollouts, advantages and the PPO update (Eqs. 8, 9).
* ``train``: the training loop over batches from a caller-supplied data generator.
* ``infer``: greedy / sampling / multi-start decoding with rotation augmentation; the
  ``rl-ppo`` registry entry point.
* ``checkpoint``: save / load with a format version and the config.

Importing ``solvers`` never imports this package; torch is needed only here.
"""
