# loupe_tracking: Embree ray casting of the CAD models, line and feature extraction, the
# registration servo, paper 000's relative pose estimation and the gripper tip from the marker.
# Only render and core below; Embree stays out of the public headers.
loupe_add_module(loupe_tracking loupe_render loupe_core)
target_link_libraries(loupe_tracking PRIVATE embree)
