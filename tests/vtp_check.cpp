// vtp_check FILE.vtp|FILE.pvd: reads a file with VTK's own XML readers and prints what
// it holds, so the tests know the writers' output opens in VTK (and so in ParaView).
// For a .pvd it reads every file the collection lists.
#include <fstream>
#include <iostream>
#include <regex>
#include <string>

#include <vtkCellData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

static int check(const std::string& file) {
    vtkNew<vtkXMLPolyDataReader> reader;
    if (!reader->CanReadFile(file.c_str())) {
        std::cerr << file << ": VTK cannot read it\n";
        return 1;
    }
    reader->SetFileName(file.c_str());
    reader->Update();
    vtkPolyData* data = reader->GetOutput();
    std::cout << file << ": points " << data->GetNumberOfPoints() << " polys " << data->GetNumberOfPolys();
    for (int k = 0; k < data->GetCellData()->GetNumberOfArrays(); ++k)
        std::cout << " cell:" << data->GetCellData()->GetArrayName(k) << "/"
                  << data->GetCellData()->GetArray(k)->GetNumberOfTuples();
    for (int k = 0; k < data->GetPointData()->GetNumberOfArrays(); ++k)
        std::cout << " point:" << data->GetPointData()->GetArrayName(k) << "/"
                  << data->GetPointData()->GetArray(k)->GetNumberOfTuples();
    std::cout << '\n';
    return data->GetNumberOfPolys() > 0 ? 0 : 1;
}

int main(int argc, char** argv) {
    if (argc != 2) {
        std::cerr << "usage: vtp_check FILE.vtp|FILE.pvd\n";
        return 2;
    }
    const std::string file = argv[1];
    if (file.size() > 4 && file.substr(file.size() - 4) == ".pvd") {
        std::ifstream in(file);
        const std::string folder = file.substr(0, file.find_last_of('/') + 1);
        std::string line;
        const std::regex entry("file=\"([^\"]+)\"");
        int status = 0, count = 0;
        while (std::getline(in, line)) {
            std::smatch match;
            if (std::regex_search(line, match, entry)) {
                status |= check(folder + match[1].str());
                ++count;
            }
        }
        std::cout << count << " data sets\n";
        return count > 0 ? status : 1;
    }
    return check(file);
}
