# An out-of-tree plugin, built against an installed ilbert only.
cmake_minimum_required(VERSION 3.22)
project(hello_ilbert_plugin LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(ilbert REQUIRED)
ilbert_add_plugin(hello_segmenter SOURCES hello_segmenter.cpp)
