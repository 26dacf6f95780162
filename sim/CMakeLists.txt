# millviz_sim: kinematics, contacts, neighbour search, integrator, observers. No rendering or plotting.
add_library(millviz_sim STATIC kinematics.cpp contact.cpp cell_grid.cpp initial_state.cpp simulation.cpp
            observers.cpp reaction.cpp proximity.cpp trajectory.cpp replay.cpp step_loop.cpp alpha_cum.cpp)
target_include_directories(millviz_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(millviz_sim PUBLIC millviz_scenes Eigen3::Eigen OpenMP::OpenMP_CXX)
