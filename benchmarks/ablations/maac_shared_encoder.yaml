# MAAC (an MLP encoder, MAAC's attention critic) with HGATSAC's way of training the encoder: one
# encoder shared by actor, critic and target critic, trained by the critic's loss, the actor
# reading it detached. Against MAAC's laptop cells (separate encoders, each trained by its own
# loss) it measures the sharing; against HGATSAC's default, the hierarchical attention. The
# navigation recipe otherwise.
algo: maac
algorithm:
  policy_kwargs:
    share_features_extractor: true
