#pragma once
// A thin RAII layer over the HDF5 C API (Debian 12 has no C++ wrapper such as HighFive): move-only
// handles that close themselves (hdf5_handles.h), failures as exceptions that name the file and
// the object (hdf5_errors.h), and the few operations the run, checkpoint and analysis files need:
// files, groups and links (hdf5_files.h), datasets (hdf5_datasets.h) and attributes
// (hdf5_attributes.h). This header includes them all.
#include "src/io/hdf5_attributes.h"
#include "src/io/hdf5_datasets.h"
#include "src/io/hdf5_errors.h"
#include "src/io/hdf5_files.h"
#include "src/io/hdf5_handles.h"
