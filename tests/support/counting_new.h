// Counts every C++ allocation of a test program: a program that links counting_new.cpp gets
// its operator new and delete (aligned forms too: TBB's and over-aligned types' go through
// them), malloc and free inside. For tests that a steady frame allocates nothing.
#pragma once

namespace px::test {

// The allocations made so far by this program's operator new (all forms, all threads).
long allocations();

}  // namespace px::test
