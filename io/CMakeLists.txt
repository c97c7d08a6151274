# io/: file formats. px_io reads and writes point clouds (cloud_io.h: PLY, Draco, PCD, LAS, OpenVDB points) and images (PNG);
# laz.h decodes LAZ chunks for the LAS reader (and copc.h's nodes), laz_writer.h encodes them for LAZ writers,
# las_writer.h writes LAS and LAZ files, copc_writer.h COPC files; http_file.h reads a remote file by HTTP range requests (libcurl).
add_library(px_io file_io.cpp cloud_io.cpp ply.cpp draco.cpp las.cpp pcd.cpp vdb.cpp png_io.cpp las_writer.cpp
            laz.cpp copc.cpp laz_codec.cpp laz_pointwise.cpp laz_layered.cpp laz_writer.cpp laz_writer_layered.cpp copc_writer.cpp
            http_file.cpp)
target_include_directories(px_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(px_io PUBLIC px_core PRIVATE PNG::PNG CURL::libcurl draco::draco pcl_io OpenVDB::openvdb TBB::tbb parallax_warnings)
# PCL is private: only pcd.cpp sees its headers (and draco.cpp Draco's, vdb.cpp OpenVDB's).
target_include_directories(px_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
