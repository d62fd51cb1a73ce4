// Writers of the result files: elements.csv, convergence.csv, form_factors.mtx,
// VTK XML PolyData (.vtp) with a ParaView .pvd time-series index, and run.json.
// Plain text writers with no VTK dependency: any VTK reader (ParaView, the sandbox) opens them.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/driver.h"

namespace rad {

// RFC 4180: quote a field that holds a comma, a quote or a line break.
std::string csvField(const std::string& text);

// With a standard error per element (stochastic solvers), three more columns standard_error_r,g,b.
void writeElementsCsv(const std::filesystem::path& file, const Mesh& mesh, const std::vector<Rgb>& radiosity,
                      const std::vector<Rgb>& standard_error = {});
void writeConvergenceCsv(const std::filesystem::path& file, const std::vector<ConvergenceRecord>& rows);
// Matrix Market coordinate real general, 1-based, entry (i, j) = F_ij, zeros left out.
void writeMatrixMarket(const std::filesystem::path& file, FormFactorMatrix& form_factors);
// Cell data: radiosity, emission, reflectance, area, surface, residual (when given),
// unshot (when given), standard_error (when given); point data: radiosity averaged over the elements at each vertex
// (area-weighted, within a surface), for Gouraud display.
void writeVtp(const std::filesystem::path& file, const Mesh& mesh, const Snapshot& snapshot);
// ParaView's time-series index: (time value, file relative to the .pvd).
void writePvd(const std::filesystem::path& file, const std::vector<std::pair<double, std::string>>& entries);

// Radiosity at each mesh point: area-weighted average of the elements that share it.
std::vector<Rgb> vertexAveraged(const Mesh& mesh, const std::vector<Rgb>& per_element);

// Reads a CSV file with a header line (RFC 4180 quoting) into rows of column -> value; a line
// with a different number of fields (cut short by an interrupted write) is skipped. No file: no rows.
std::vector<std::map<std::string, std::string>> readCsvRows(const std::filesystem::path& file);

// Opens a file for writing or throws UserError naming it.
std::ofstream openForWriting(const std::filesystem::path& file);

}  // namespace rad
