# A small MvP model (official config format) for the service tests: PoseResNet-18, 192x128 input,
# 2 decoder layers, 5 person queries, 3 views. Its weights are made by `mvpctl model init`.
BACKBONE_MODEL: pose_resnet
MODEL: multi_person_posenet
DATASET:
  COLOR_RGB: true
  ROOTIDX: 2
  CAMERA_NUM: 3
NETWORK:
  IMAGE_SIZE: [192, 128]
  HEATMAP_SIZE: [48, 32]
  NUM_JOINTS: 15
POSE_RESNET:
  FINAL_CONV_KERNEL: 1
  DECONV_WITH_BIAS: false
  NUM_DECONV_LAYERS: 3
  NUM_DECONV_FILTERS: [256, 256, 256]
  NUM_DECONV_KERNELS: [4, 4, 4]
  NUM_LAYERS: 18
MULTI_PERSON:
  SPACE_SIZE: [8000.0, 8000.0, 2000.0]
  SPACE_CENTER: [0.0, 0.0, 1000.0]
DECODER:
  d_model: 256
  nhead: 8
  dim_feedforward: 1024
  activation: relu
  num_feature_levels: 1
  dec_n_points: 4
  num_decoder_layers: 2
  num_instance: 5
  num_keypoints: 15
  with_pose_refine: true
  pred_class_fuse: mean
  fuse_view_feats: cat_proj
  query_embed_type: person_joint
  projattn_posembed_mode: use_rayconv
  num_views: 3
  pose_embed_layer: 3
  use_feat_level: [0, 1, 2]
  query_adaptation: true
  inference_conf_thr: [0.0]
  convert_joint_format_indices: null
