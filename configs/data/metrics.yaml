# Diversity and human-likeness hyper-parameters (paper App. H.2, Eq. 25-28):
# synmandex_data/metrics/config.py DiversityConfig. Included by diversity.yaml as its `metrics` section.
entropy_bins: 100              # histogram bins per joint over its limits (DexGraspNet's mean per-joint entropy, nats)
entropy_candidates: admitted   # admitted: candidates that passed the gated static checks below | all
sigma_r: 0.5                   # HMC anchor kernel bandwidth (Eq. 26), descriptor units (a refined seed lies ~0.8 from its own anchor)
sigma: 0.5                     # DPP kernel bandwidth (Eq. 27), descriptor units (anchors of one object lie 1-1.7 apart)
normalize_dpp: true            # divide Eq. 27 by log 2 (its value for distinct grasps of weight 1): DPP, PCD in [0, 1]
human_scale_anchor: palm       # human pre-grasps resized to the robot palm length as retargeting does (palm | wrist | none)
human_frame: contact           # corpus frame for the human-likeness proxy and corpus-built anchors: contact | pre_contact
descriptor:                    # phi_i per hand: each group / sqrt(its size) x weight
  group_weights: {position: 1.0, orientation: 1.0, approach: 1.0, joints: 1.0, fingertips: 1.0, contacts: 1.0}
  tip_distance_clip: 0.05      # m: fingertip-surface signed distance clipped to +-this, divided by it
  contact_scale: 0.005         # m: region contact feature exp(-max(d, 0) / contact_scale)
weights:                       # Eq. 25: w = sigma((Q - tau_q) / temperature_q) * sigma((H - tau_h) / temperature_h)
  tau_q: 0.0                   # Q = G1 (Q1); 0 = the force-closure threshold
  temperature_q: 0.01
  tau_h: -0.05                 # m; H = -(mean keypoint distance to the nearest human pre-grasp); retargeted seeds: 12-17 mm
  temperature_h: 0.01          # m
  gate_failures: [penetration, table_collision, self_collision, too_few_contacts]   # w = 0 for these failures
