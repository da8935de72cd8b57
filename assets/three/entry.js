// The 3-D view's part of three.js (0.187.0, npm), as one global `THREE` for an inline <script>.
import {
  AmbientLight, Box3, BoxGeometry, Color, CylinderGeometry, DirectionalLight, GridHelper, Group,
  Matrix4, Mesh, MeshStandardMaterial, PerspectiveCamera, Quaternion, Scene, SphereGeometry,
  Vector3, WebGLRenderer, AxesHelper, Euler, CapsuleGeometry, DoubleSide,
} from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { STLLoader } from "three/examples/jsm/loaders/STLLoader.js";
import { ColladaLoader } from "three/examples/jsm/loaders/ColladaLoader.js";
import { OBJLoader } from "three/examples/jsm/loaders/OBJLoader.js";
window.THREE = {
  AmbientLight, Box3, BoxGeometry, Color, CylinderGeometry, DirectionalLight, GridHelper, Group,
  Matrix4, Mesh, MeshStandardMaterial, PerspectiveCamera, Quaternion, Scene, SphereGeometry,
  Vector3, WebGLRenderer, AxesHelper, Euler, CapsuleGeometry, DoubleSide,
  OrbitControls, STLLoader, ColladaLoader, OBJLoader,
};
