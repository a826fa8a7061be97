# MvP model configuration of the mvpd demo, in the official sail-sg/mvp config format (the
# sections and keys of configs/panoptic/best_model_config.yaml that shape the network).
# A light model for interactive speed on a 2-core CPU: PoseResNet-18 backbone with 128-channel
# deconvolutions, 256x192 input, a 128-wide transformer with 3 decoder layers, 10 person queries
# of the 15 Panoptic joints, 5 views. The capture space is 6 x 6 x 2 m around the synthetic
# rig's volume (its walkers stay within 2.3 m of the centre).
#
# Its checkpoint, demo-r18-5view.pth (float16), was trained by the project with mvpctl train on
# config/examples/synthetic-5cam.yaml: scripts/train-demo-model.sh has the exact commands and
# seeds, demo-r18-5view.training/ the logs and curves, docs/performance.md its accuracy
# (scripts/eval-demo-model.sh). It knows this rig and its synthetic capsule people only.
BACKBONE_MODEL: pose_resnet
MODEL: multi_person_posenet
DATASET:
  COLOR_RGB: true
  TRAIN_DATASET: synthetic
  TEST_DATASET: synthetic
  ROOTIDX: 2
  CAMERA_NUM: 5
NETWORK:
  IMAGE_SIZE: [256, 192]
  HEATMAP_SIZE: [64, 48]
  NUM_JOINTS: 15
POSE_RESNET:
  FINAL_CONV_KERNEL: 1
  DECONV_WITH_BIAS: false
  NUM_DECONV_LAYERS: 3
  NUM_DECONV_FILTERS: [128, 128, 128]
  NUM_DECONV_KERNELS: [4, 4, 4]
  NUM_LAYERS: 18
MULTI_PERSON:
  SPACE_SIZE: [6000.0, 6000.0, 2000.0]
  SPACE_CENTER: [0.0, 0.0, 1000.0]
  MAX_PEOPLE_NUM: 10
DECODER:
  d_model: 128
  nhead: 8
  dim_feedforward: 512
  dropout: 0.1
  activation: relu
  num_feature_levels: 1
  dec_n_points: 4
  num_decoder_layers: 3
  return_intermediate_dec: true
  num_instance: 10
  num_keypoints: 15
  with_pose_refine: true
  aux_loss: true
  pred_class_fuse: mean
  fuse_view_feats: cat_proj
  query_embed_type: person_joint
  projattn_posembed_mode: use_rayconv
  num_views: 5
  pose_embed_layer: 3
  use_feat_level: [0, 1, 2]
  query_adaptation: true
  inference_conf_thr: [0.1]
  convert_joint_format_indices: null
