//! What each VTK cell-type code means to tetvr: a volume cell to keep (and how many of its nodes are
//! corners), a lower-dimensional cell to skip (boundary triangles, edges), or a cell it cannot take.

/// The linear shape a volume cell is reduced to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Tet,
    Hex,
    /// VTK's voxel: an axis-aligned hex with nodes in raster order (0,1,3,2,4,5,7,6 of a hex).
    Voxel,
    Wedge,
    Pyramid,
    /// VTK's pentagonal prism: corners 0-4 one pentagon, 5-9 the other, i + 5 opposite i.
    PentagonalPrism,
    /// VTK's hexagonal prism: corners 0-5 one hexagon, 6-11 the other, i + 6 opposite i.
    HexagonalPrism,
}

impl Shape {
    pub fn corners(self) -> usize {
        match self {
            Shape::Tet => 4,
            Shape::Hex | Shape::Voxel => 8,
            Shape::Wedge => 6,
            Shape::Pyramid => 5,
            Shape::PentagonalPrism => 10,
            Shape::HexagonalPrism => 12,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeCount {
    Exactly(usize),
    AtLeast(usize),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellClass {
    /// A volume cell. `higher_order` cells keep only their corner nodes (the first `shape.corners()`).
    Volume { shape: Shape, nodes: NodeCount, higher_order: bool },
    /// A polyhedron given by its faces (`polyhedron::POLYHEDRON`, a face stream as its connectivity).
    Polyhedron,
    /// Points, lines and surfaces: skipped, counted in the load report.
    LowerDimensional,
    /// A volume cell tetvr does not split (polyhedra, convex point sets).
    Unsupported(&'static str),
}

pub const VTK_TETRA: u8 = 10;
pub const VTK_HEXAHEDRON: u8 = 12;
pub const VTK_WEDGE: u8 = 13;
pub const VTK_PYRAMID: u8 = 14;
pub const VTK_QUADRATIC_TETRA: u8 = 24;

/// Classify a VTK cell-type code; `None` for a code VTK does not define.
pub fn classify(code: u8) -> Option<CellClass> {
    use CellClass::*;
    use NodeCount::*;
    let vol = |shape, n, higher_order| Volume { shape, nodes: n, higher_order };
    Some(match code {
        0..=9 | 21 | 22 | 23 | 28 | 30 | 34 | 35 | 36 | 68 | 69 | 70 | 75 | 76 | 77 => LowerDimensional,
        10 => vol(Shape::Tet, Exactly(4), false),
        11 => vol(Shape::Voxel, Exactly(8), false),
        12 => vol(Shape::Hex, Exactly(8), false),
        13 => vol(Shape::Wedge, Exactly(6), false),
        14 => vol(Shape::Pyramid, Exactly(5), false),
        24 => vol(Shape::Tet, Exactly(10), true),
        25 => vol(Shape::Hex, Exactly(20), true),
        26 => vol(Shape::Wedge, Exactly(15), true),
        27 => vol(Shape::Pyramid, Exactly(13), true),
        29 => vol(Shape::Hex, Exactly(27), true),
        31 => vol(Shape::Wedge, Exactly(12), true),
        32 => vol(Shape::Wedge, Exactly(18), true),
        33 => vol(Shape::Hex, Exactly(24), true),
        37 => vol(Shape::Pyramid, Exactly(19), true),
        71 | 78 => vol(Shape::Tet, AtLeast(4), true),
        72 | 79 => vol(Shape::Hex, AtLeast(8), true),
        73 | 80 => vol(Shape::Wedge, AtLeast(6), true),
        74 | 81 => vol(Shape::Pyramid, AtLeast(5), true),
        15 => vol(Shape::PentagonalPrism, Exactly(10), false),
        16 => vol(Shape::HexagonalPrism, Exactly(12), false),
        41 => Unsupported("convex point set"),
        42 => Unsupported("polyhedron"),
        super::polyhedron::POLYHEDRON => Polyhedron,
        _ => return None,
    })
}
