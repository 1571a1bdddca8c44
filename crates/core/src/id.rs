//! Typed row ids. Each table addresses its rows with its own `u32` newtype so a triangle id can
//! never be used to index the material table by mistake.

macro_rules! row_id {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
        #[repr(transparent)]
        pub struct $name(pub u32);

        impl $name {
            /// Wraps a raw row index.
            #[must_use]
            pub const fn new(index: u32) -> Self {
                Self(index)
            }

            /// The raw row index.
            #[must_use]
            pub const fn get(self) -> u32 {
                self.0
            }

            /// The row index as `usize`, for indexing columns.
            #[must_use]
            pub const fn index(self) -> usize {
                self.0 as usize
            }
        }
    };
}

row_id!(
    /// A row of [`crate::Vertices`].
    VertexId
);
row_id!(
    /// A row of [`crate::Triangles`] (a scene triangle).
    TriangleId
);
row_id!(
    /// A row of [`crate::Materials`].
    MaterialId
);
row_id!(
    /// A row of [`crate::Lights`].
    LightId
);
row_id!(
    /// A node of the source file's node graph (glTF node index, or OBJ model index).
    NodeId
);
