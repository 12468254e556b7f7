# The layers in integrators/ (cmake/layers.txt):
#   cwm_integrators  sub-steps, schemes and the stepper, analytic force fields (header templates
#                    plus the scheme grammar, presets, variant tables and field specs); links core.
#   cwm_reference    continuous models and the reference solvers (SUNDIALS CVODE/ARKODE,
#                    Boost.Odeint), and the reference run of a field spec (reference_run.*,
#                    which may name the world model: so above the model and runs layers); its
#                    own library so that only what solves links SUNDIALS.
#   cwm_fits         Hodge fits and identification (Ceres), above the model layer: they fit the
#                    world model's force.
cwm_layer_sources(integrators CWM_INTEGRATOR_SOURCES)
add_library(cwm_integrators STATIC ${CWM_INTEGRATOR_SOURCES})
target_link_libraries(cwm_integrators PUBLIC cwm_core)

cwm_layer_sources(reference CWM_REFERENCE_SOURCES)
add_library(cwm_reference STATIC ${CWM_REFERENCE_SOURCES})
target_link_libraries(cwm_reference PUBLIC cwm_runs SUNDIALS::cvode_shared SUNDIALS::arkode_shared
                                           SUNDIALS::nvecserial_shared)

cwm_layer_sources(fits CWM_FITS_SOURCES)
add_library(cwm_fits STATIC ${CWM_FITS_SOURCES})
target_link_libraries(cwm_fits PUBLIC cwm_model Ceres::ceres)
