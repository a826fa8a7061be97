# A tiny MvP for the training tests (official config format): PoseResNet-18 at 96x64, 32-wide
# transformer, 2 decoder layers, 3 person queries, 2 views. Trains a few hundred iterations in
# seconds on 2 cores.
BACKBONE_MODEL: pose_resnet
MODEL: multi_person_posenet
DATASET:
  COLOR_RGB: true
  CAMERA_NUM: 2
NETWORK:
  IMAGE_SIZE: [96, 64]
  NUM_JOINTS: 15
POSE_RESNET:
  NUM_LAYERS: 18
  DECONV_WITH_BIAS: false
  NUM_DECONV_LAYERS: 3
  NUM_DECONV_FILTERS: [32, 32, 32]
  NUM_DECONV_KERNELS: [4, 4, 4]
  FINAL_CONV_KERNEL: 1
MULTI_PERSON:
  SPACE_SIZE: [8000.0, 8000.0, 2000.0]
  SPACE_CENTER: [0.0, 0.0, 1000.0]
TRAIN:
  LR: 0.001
DECODER:
  d_model: 32
  nhead: 4
  dim_feedforward: 64
  dec_n_points: 4
  num_decoder_layers: 2
  num_instance: 3
  num_keypoints: 15
  with_pose_refine: true
  aux_loss: true
  match_coord: norm
  pred_class_fuse: mean
  fuse_view_feats: cat_proj
  query_embed_type: person_joint
  projattn_posembed_mode: use_rayconv
  pose_embed_layer: 3
  use_feat_level: [0, 1, 2]
  query_adaptation: true
