#include "io/output.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/errors.h"

namespace rad {

std::ofstream openForWriting(const std::filesystem::path& file) {
    std::ofstream out(file);
    if (!out) throw UserError(file.string() + ": cannot write");
    out.precision(17);
    return out;
}

namespace {
void finish(std::ofstream& out, const std::filesystem::path& file) {
    out.flush();
    if (!out) throw UserError(file.string() + ": write failed (disk full?)");
}

// Shortest text that reads back to the same double (std::to_chars' shortest round trip).
std::string number(double v) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
    return std::string(buffer, result.ptr);
}
}  // namespace

namespace {
// One record: fields split at commas outside quotes, "" inside quotes is a quote.
std::vector<std::string> readCsvRecord(std::istream& in, bool& any) {
    std::vector<std::string> fields;
    std::string field;
    bool quoted = false;
    any = false;
    char c;
    while (in.get(c)) {
        any = true;
        if (quoted) {
            if (c != '"') field += c;
            else if (in.peek() == '"') field += char(in.get());
            else quoted = false;
        } else if (c == '"') {
            quoted = true;
        } else if (c == ',') {
            fields.push_back(field);
            field.clear();
        } else if (c == '\n') {
            break;
        } else if (c != '\r') {
            field += c;
        }
    }
    if (any) fields.push_back(field);
    return fields;
}
}  // namespace

std::vector<std::map<std::string, std::string>> readCsvRows(const std::filesystem::path& file) {
    std::vector<std::map<std::string, std::string>> rows;
    std::ifstream in(file);
    if (!in) return rows;
    bool any = false;
    const std::vector<std::string> header = readCsvRecord(in, any);
    while (true) {
        const std::vector<std::string> fields = readCsvRecord(in, any);
        if (!any) break;
        if (fields.size() != header.size()) continue;
        std::map<std::string, std::string> row;
        for (std::size_t k = 0; k < header.size(); ++k) row[header[k]] = fields[k];
        rows.push_back(std::move(row));
    }
    return rows;
}

std::string csvField(const std::string& text) {
    if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
    std::string out = "\"";
    for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
}

void writeElementsCsv(const std::filesystem::path& file, const Mesh& mesh, const std::vector<Rgb>& radiosity,
                      const std::vector<Rgb>& standard_error) {
    auto out = openForWriting(file);
    const bool with_error = standard_error.size() == mesh.size() && !standard_error.empty();
    out << "id,surface,area,cx,cy,cz,nx,ny,nz,rho_r,rho_g,rho_b,emission_r,emission_g,emission_b,"
           "radiosity_r,radiosity_g,radiosity_b,parent"
        << (with_error ? ",standard_error_r,standard_error_g,standard_error_b" : "") << '\n';
    for (std::size_t i = 0; i < mesh.size(); ++i) {
        const Element& e = mesh.elements[i];
        out << i << ',' << csvField(mesh.surfaces[std::size_t(e.surface)].name) << ',' << number(e.area);
        for (const Vec3* v : {&e.centroid, &e.normal, &e.reflectance, &e.emission, &radiosity[i]})
            out << ',' << number(v->x) << ',' << number(v->y) << ',' << number(v->z);
        out << ',' << e.parent;
        if (with_error)
            out << ',' << number(standard_error[i].x) << ',' << number(standard_error[i].y) << ',' << number(standard_error[i].z);
        out << '\n';
    }
    finish(out, file);
}

void writeConvergenceCsv(const std::filesystem::path& file, const std::vector<ConvergenceRecord>& rows) {
    auto out = openForWriting(file);
    out << "iteration,time_s,residual,unshot_power\n";
    for (const ConvergenceRecord& r : rows) {
        out << r.iteration << ',' << number(r.time_s) << ',' << number(r.residual) << ',';
        if (std::isfinite(r.unshot_power)) out << number(r.unshot_power);
        out << '\n';
    }
    finish(out, file);
}

void writeMatrixMarket(const std::filesystem::path& file, FormFactorMatrix& form_factors) {
    const std::size_t n = form_factors.size();
    std::size_t nonzeros = 0;
    for (std::size_t i = 0; i < n; ++i)
        for (double f : form_factors.row(i)) nonzeros += f != 0.0;
    auto out = openForWriting(file);
    out << "%%MatrixMarket matrix coordinate real general\n"
        << "% form factors F_ij: entry (i, j) is the fraction of the power leaving element i-1 that reaches element j-1\n"
        << n << ' ' << n << ' ' << nonzeros << '\n';
    for (std::size_t i = 0; i < n; ++i) {
        const auto row = form_factors.row(i);
        for (std::size_t j = 0; j < n; ++j)
            if (row[j] != 0.0) out << i + 1 << ' ' << j + 1 << ' ' << number(row[j]) << '\n';
    }
    finish(out, file);
}

std::vector<Rgb> vertexAveraged(const Mesh& mesh, const std::vector<Rgb>& per_element) {
    std::vector<Rgb> sum(mesh.points.size(), Rgb(0.0));
    std::vector<double> weight(mesh.points.size(), 0.0);
    for (std::size_t i = 0; i < mesh.size(); ++i)
        for (int v : mesh.elements[i].vertex_ids) {
            sum[std::size_t(v)] += mesh.elements[i].area * per_element[i];  // B_v = sum A_i B_i / sum A_i
            weight[std::size_t(v)] += mesh.elements[i].area;
        }
    for (std::size_t v = 0; v < sum.size(); ++v)
        if (weight[v] > 0.0) sum[v] /= weight[v];
    // T-vertices take the value of the edge they lie on (coarsest first), so there is no crack.
    for (const Anchor& anchor : mesh.anchors)
        sum[std::size_t(anchor.point)] = (1.0 - anchor.t) * sum[std::size_t(anchor.a)] + anchor.t * sum[std::size_t(anchor.b)];
    return sum;
}

namespace {
void rgbArray(std::ofstream& out, const char* name, const std::vector<Rgb>& values) {
    out << "        <DataArray type=\"Float64\" Name=\"" << name << "\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const Rgb& v : values) out << number(v.r) << ' ' << number(v.g) << ' ' << number(v.b) << '\n';
    out << "        </DataArray>\n";
}
}  // namespace

void writeVtp(const std::filesystem::path& file, const Mesh& mesh, const Snapshot& snapshot) {
    auto out = openForWriting(file);
    const std::size_t n = mesh.size();
    std::vector<Rgb> emission(n), reflectance(n);
    for (std::size_t i = 0; i < n; ++i) {
        emission[i] = mesh.elements[i].emission;
        reflectance[i] = mesh.elements[i].reflectance;
    }
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        << "  <PolyData>\n"
        << "    <FieldData>\n"
        << "      <DataArray type=\"Int64\" Name=\"iteration\" NumberOfTuples=\"1\" format=\"ascii\">"
        << snapshot.iteration << "</DataArray>\n"
        << "      <DataArray type=\"Float64\" Name=\"residual\" NumberOfTuples=\"1\" format=\"ascii\">"
        << number(snapshot.residual) << "</DataArray>\n"
        << "    </FieldData>\n"
        << "    <Piece NumberOfPoints=\"" << mesh.points.size() << "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
        << "NumberOfStrips=\"0\" NumberOfPolys=\"" << n << "\">\n"
        << "      <PointData Scalars=\"radiosity_smooth\">\n";
    rgbArray(out, "radiosity_smooth", vertexAveraged(mesh, snapshot.radiosity));
    out << "      </PointData>\n      <CellData Scalars=\"radiosity\">\n";
    rgbArray(out, "radiosity", snapshot.radiosity);
    rgbArray(out, "emission", emission);
    rgbArray(out, "reflectance", reflectance);
    if (snapshot.residual_per_element.size() == n) rgbArray(out, "residual", snapshot.residual_per_element);
    if (snapshot.unshot.size() == n) rgbArray(out, "unshot", snapshot.unshot);
    if (snapshot.standard_error.size() == n) rgbArray(out, "standard_error", snapshot.standard_error);
    out << "        <DataArray type=\"Float64\" Name=\"area\" format=\"ascii\">\n";
    for (const Element& e : mesh.elements) out << number(e.area) << '\n';
    out << "        </DataArray>\n        <DataArray type=\"Int32\" Name=\"surface\" format=\"ascii\">\n";
    for (const Element& e : mesh.elements) out << e.surface << '\n';
    out << "        </DataArray>\n      </CellData>\n      <Points>\n"
        << "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const Vec3& p : mesh.points) out << number(p.x) << ' ' << number(p.y) << ' ' << number(p.z) << '\n';
    out << "        </DataArray>\n      </Points>\n      <Polys>\n"
        << "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (const Element& e : mesh.elements) {
        for (std::size_t k = 0; k < e.vertex_ids.size(); ++k) out << (k ? " " : "") << e.vertex_ids[k];
        out << '\n';
    }
    out << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    std::size_t offset = 0;
    for (const Element& e : mesh.elements) out << (offset += e.vertex_ids.size()) << '\n';
    out << "        </DataArray>\n      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    finish(out, file);
}

void writePvd(const std::filesystem::path& file, const std::vector<std::pair<double, std::string>>& entries) {
    auto out = openForWriting(file);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        << "  <Collection>\n";
    for (const auto& [time, name] : entries)
        out << "    <DataSet timestep=\"" << number(time) << "\" group=\"\" part=\"0\" file=\"" << name << "\"/>\n";
    out << "  </Collection>\n</VTKFile>\n";
    finish(out, file);
}

}  // namespace rad
