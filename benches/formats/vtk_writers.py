"""The .vtu (zlib) and EnSight Gold (C binary) copies of an Exodus file, written by VTK's own writers
under ParaView's pvpython, for benches/formats.sh:

    xvfb-run -a pvpython benches/formats/vtk_writers.py IN.exo OUT.vtu OUT_DIR/NAME.case

The EnSight writer names its case file NAME.0.case and needs a BlockId cell array (all 1 here)."""
import os
import sys

from paraview import servermanager as sm
from paraview.simple import Calculator, ExodusIIReader, MergeBlocks, SaveData
from vtkmodules.vtkIOParallel import vtkEnSightWriter

src, vtu, case = sys.argv[1:4]
reader = ExodusIIReader(FileName=src)
reader.UpdatePipelineInformation()
reader.PointVariables = ["p"]
reader.GenerateObjectIdCellArray = 0
reader.GenerateGlobalElementIdArray = 0
reader.GenerateGlobalNodeIdArray = 0
merged = MergeBlocks(Input=reader)
merged.UpdatePipeline(0.0)
SaveData(vtu, proxy=merged, PointDataArrays=["p"], CellDataArrays=[], CompressorType="ZLib", DataMode="Appended", EncodeAppendedData=0)
blocks = Calculator(Input=merged, AttributeType="Cell Data", ResultArrayName="BlockId", Function="1", ResultArrayType="Int")
blocks.UpdatePipeline(0.0)
writer = vtkEnSightWriter()
writer.SetInputData(sm.Fetch(blocks))
writer.SetPath(os.path.dirname(os.path.abspath(case)))
writer.SetBaseName(os.path.splitext(os.path.basename(case))[0])
writer.SetNumberOfBlocks(1)
writer.SetBlockIDs([1])
writer.Write()
writer.WriteCaseFile(1)
