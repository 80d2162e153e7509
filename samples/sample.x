xof 0303txt 0032
// io_scene_x sample: written by samples/make_sample.py

template Vector {
 <3D82AB5E-62DA-11CF-AB39-0020AF71E433>
 FLOAT x;
 FLOAT y;
 FLOAT z;
}

template Coords2d {
 <F6F23F44-7686-11CF-8F52-0040333594A3>
 FLOAT u;
 FLOAT v;
}

template Matrix4x4 {
 <F6F23F45-7686-11CF-8F52-0040333594A3>
 array FLOAT matrix[16];
}

template ColorRGBA {
 <35FF44E0-6C7C-11CF-8F52-0040333594A3>
 FLOAT red;
 FLOAT green;
 FLOAT blue;
 FLOAT alpha;
}

template ColorRGB {
 <D3E16E81-7835-11CF-8F52-0040333594A3>
 FLOAT red;
 FLOAT green;
 FLOAT blue;
}

template TextureFilename {
 <A42790E1-7810-11CF-8F52-0040333594A3>
 STRING filename;
}

template Material {
 <3D82AB4D-62DA-11CF-AB39-0020AF71E433>
 ColorRGBA faceColor;
 FLOAT power;
 ColorRGB specularColor;
 ColorRGB emissiveColor;
 [...]
}

template MeshFace {
 <3D82AB5F-62DA-11CF-AB39-0020AF71E433>
 DWORD nFaceVertexIndices;
 array DWORD faceVertexIndices[nFaceVertexIndices];
}

template MeshTextureCoords {
 <F6F23F40-7686-11CF-8F52-0040333594A3>
 DWORD nTextureCoords;
 array Coords2d textureCoords[nTextureCoords];
}

template MeshMaterialList {
 <F6F23F42-7686-11CF-8F52-0040333594A3>
 DWORD nMaterials;
 DWORD nFaceIndexes;
 array DWORD faceIndexes[nFaceIndexes];
 [Material <3D82AB4D-62DA-11CF-AB39-0020AF71E433>]
}

template MeshNormals {
 <F6F23F43-7686-11CF-8F52-0040333594A3>
 DWORD nNormals;
 array Vector normals[nNormals];
 DWORD nFaceNormals;
 array MeshFace faceNormals[nFaceNormals];
}

template Mesh {
 <3D82AB44-62DA-11CF-AB39-0020AF71E433>
 DWORD nVertices;
 array Vector vertices[nVertices];
 DWORD nFaces;
 array MeshFace faces[nFaces];
 [...]
}

template FrameTransformMatrix {
 <F6F23F41-7686-11CF-8F52-0040333594A3>
 Matrix4x4 frameMatrix;
}

template Frame {
 <3D82AB46-62DA-11CF-AB39-0020AF71E433>
 [...]
}

Frame Root {
 FrameTransformMatrix {
  1.000000,0.000000,0.000000,0.000000,0.000000,1.000000,0.000000,0.000000,0.000000,0.000000,1.000000,0.000000,0.000000,0.000000,0.000000,1.000000;;
 }

 Frame Cube {
  FrameTransformMatrix {
   0.866025,0.000000,-0.500000,0.000000,0.000000,1.000000,0.000000,0.000000,0.500000,0.000000,0.866025,0.000000,0.000000,1.000000,0.000000,1.000000;;
  }

  Mesh CubeMesh {
   24;
   -1.000000;1.000000;-1.000000;,
   1.000000;1.000000;-1.000000;,
   1.000000;-1.000000;-1.000000;,
   -1.000000;-1.000000;-1.000000;,
   1.000000;1.000000;1.000000;,
   -1.000000;1.000000;1.000000;,
   -1.000000;-1.000000;1.000000;,
   1.000000;-1.000000;1.000000;,
   1.000000;1.000000;-1.000000;,
   1.000000;1.000000;1.000000;,
   1.000000;-1.000000;1.000000;,
   1.000000;-1.000000;-1.000000;,
   -1.000000;1.000000;1.000000;,
   -1.000000;1.000000;-1.000000;,
   -1.000000;-1.000000;-1.000000;,
   -1.000000;-1.000000;1.000000;,
   -1.000000;1.000000;1.000000;,
   1.000000;1.000000;1.000000;,
   1.000000;1.000000;-1.000000;,
   -1.000000;1.000000;-1.000000;,
   1.000000;-1.000000;1.000000;,
   -1.000000;-1.000000;1.000000;,
   -1.000000;-1.000000;-1.000000;,
   1.000000;-1.000000;-1.000000;;
   6;
   4;0,1,2,3;,
   4;4,5,6,7;,
   4;8,9,10,11;,
   4;12,13,14,15;,
   4;16,17,18,19;,
   4;20,21,22,23;;

   MeshNormals {
    6;
    0.000000;0.000000;-1.000000;,
    0.000000;0.000000;1.000000;,
    1.000000;0.000000;0.000000;,
    -1.000000;0.000000;0.000000;,
    0.000000;1.000000;0.000000;,
    0.000000;-1.000000;0.000000;;
    6;
    4;0,0,0,0;,
    4;1,1,1,1;,
    4;2,2,2,2;,
    4;3,3,3,3;,
    4;4,4,4,4;,
    4;5,5,5,5;;
   }

   MeshTextureCoords {
    24;
    0.000000;0.000000;,
    1.000000;0.000000;,
    1.000000;1.000000;,
    0.000000;1.000000;,
    0.000000;0.000000;,
    1.000000;0.000000;,
    1.000000;1.000000;,
    0.000000;1.000000;,
    0.000000;0.000000;,
    1.000000;0.000000;,
    1.000000;1.000000;,
    0.000000;1.000000;,
    0.000000;0.000000;,
    1.000000;0.000000;,
    1.000000;1.000000;,
    0.000000;1.000000;,
    0.000000;0.000000;,
    1.000000;0.000000;,
    1.000000;1.000000;,
    0.000000;1.000000;,
    0.000000;0.000000;,
    1.000000;0.000000;,
    1.000000;1.000000;,
    0.000000;1.000000;;
   }

   MeshMaterialList {
    2;
    6;
    1,1,1,1,0,0;
    Material Red {
     0.800000;0.100000;0.100000;1.000000;;
     20.000000;
     0.500000;0.500000;0.500000;;
     0.000000;0.000000;0.000000;;
    }
    Material Checker {
     1.000000;1.000000;1.000000;1.000000;;
     8.000000;
     0.200000;0.200000;0.200000;;
     0.000000;0.000000;0.000000;;
     TextureFilename {
      "checker.bmp";
     }
    }
   }
  }
 }
}
