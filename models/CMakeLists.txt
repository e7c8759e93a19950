# The committed default model(s), turned into static libraries at build time.
# default.hbw: the trained HBEO-MDN model (models/README.md, scripts/train-default).
# Users link hbeo::model_default themselves (firmware_demo/, tests/CMakeLists.txt).
include(HbeoModel)
hbeo_add_model(TARGET hbeo_model_default WEIGHTS ${CMAKE_CURRENT_SOURCE_DIR}/default.hbw NAME default)
add_library(hbeo::model_default ALIAS hbeo_model_default)
