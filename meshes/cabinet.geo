// drumvib: front-loading washing-machine cabinet, sheet-steel shell model.
//
// Units: METRES (SI).  Frame: X = drum axis (front-back, FRONT at +X),
// Y up (floor at y = 0), Z lateral.  Origin at the floor centre of the
// footprint.  "left" = -Z side, "right" = +Z side: the machine's own left
// and right when it faces +X (a person standing in front of the door sees
// "left" on their right hand).
//
// Mesh: all-quad, structured.  Every panel is cut into rectangles on a
// common set of break lines (Xs, Ys, Zs below) so that each piece is a
// 4-sided transfinite patch; the door opening sits in an O-grid of four
// patches.  Pieces are glued with BooleanFragments (conforming: shared
// curves and nodes at every joint).  Every interface point is a corner of
// some pieces, hence a real mesh node.
//
// Parameter: h = target element edge length [m] (set with -setnumber h V
// or gmsh.parser.setNumber("h", [V]) before opening).  make_meshes.py uses
// h = 0.0355 (~2k quads), 0.00825 (~37k), 0.0041 (~150k).
//
// Physical groups
//   surfaces : front, back, left, right, top, base_frame, base_cross,
//              door_ring, rear_flange
//   curves   : bottom_edge (outer bottom edges of the four walls, y = 0)
//   points   : feet (4 bottom corners), spring_top_left, spring_top_right,
//              damper_bottom_left, damper_bottom_right (one node each)

SetFactory("OpenCASCADE");
If (!Exists(h))
  h = 0.0355;   // default: the ~2k-quad mesh
EndIf

W  = 0.595;      // width  (Z)
H  = 0.85;       // height (Y)
D  = 0.57;       // depth  (X)
xf = D/2;        // front plane
xb = -D/2;       // back plane
zl = -W/2;       // left wall  (-Z)
zr =  W/2;       // right wall (+Z)
bf = 0.04;       // base frame: inward horizontal flange width at y = 0
c  = 0.03;       // half width (X) of the base cross member (damper seat)
zd = 0.2;        // damper points at z = +-zd on the cross member
yc = 0.48;       // door centre height
rd = 0.16;       // door opening radius (diameter 320 mm)
td = 0.03;       // door ring (collar) depth, pointing inward (-X)
a  = W/2 - bf;   // half size of the square around the door (O-grid)
y1 = 0.04;       // rear flange: bottom end
ys = 0.81;       // spring attachment height = top end of the rear flange
g  = 0.03;       // rear flange width (folded at 45 deg into the cabinet)
gd = g/Sqrt(2);

Xs[] = {xb, xb+bf, -c, 0, c, xf-bf, xf};
Ys[] = {0, y1, yc-a, yc+a, ys, H};
Zs[] = {zl, -a, a, zr};

// ---------------------------------------------------------------- helper
// Quad: plane surface through the 4 corners P[0..3] (given in order).
Macro Quad
  For qi In {0:3}
    qp[qi] = newp; Point(qp[qi]) = {P[3*qi], P[3*qi+1], P[3*qi+2]};
  EndFor
  For qi In {0:3}
    ql[qi] = newc; Line(ql[qi]) = {qp[qi], qp[(qi+1)%4]};
  EndFor
  qll = newcl; Curve Loop(qll) = {ql[0], ql[1], ql[2], ql[3]};
  qs = news; Plane Surface(qs) = {qll};
Return

// ---------------------------------------------------------------- walls
// side walls (z = zl, zr): Xs x Ys
For k In {0:1}
  zw = (k == 0) ? zl : zr;
  For i In {0:#Xs[]-2}
    For j In {0:#Ys[]-2}
      P[] = {Xs[i],Ys[j],zw, Xs[i+1],Ys[j],zw, Xs[i+1],Ys[j+1],zw, Xs[i],Ys[j+1],zw};
      Call Quad;
    EndFor
  EndFor
EndFor
// back (x = xb): Zs x Ys
For i In {0:#Zs[]-2}
  For j In {0:#Ys[]-2}
    P[] = {xb,Ys[j],Zs[i], xb,Ys[j],Zs[i+1], xb,Ys[j+1],Zs[i+1], xb,Ys[j+1],Zs[i]};
    Call Quad;
  EndFor
EndFor
// front (x = xf): Zs x Ys without the door square (i = 1, j = 2)
For i In {0:#Zs[]-2}
  For j In {0:#Ys[]-2}
    If (!(i == 1 && j == 2))
      P[] = {xf,Ys[j],Zs[i], xf,Ys[j],Zs[i+1], xf,Ys[j+1],Zs[i+1], xf,Ys[j+1],Zs[i]};
      Call Quad;
    EndIf
  EndFor
EndFor
// top (y = H): Xs x Zs
For i In {0:#Xs[]-2}
  For k In {0:#Zs[]-2}
    P[] = {Xs[i],H,Zs[k], Xs[i+1],H,Zs[k], Xs[i+1],H,Zs[k+1], Xs[i],H,Zs[k+1]};
    Call Quad;
  EndFor
EndFor
// base frame (y = 0): the cells of Xs x Zs that touch the outer rectangle
For i In {0:#Xs[]-2}
  For k In {0:#Zs[]-2}
    If (i == 0 || i == #Xs[]-2 || k == 0 || k == #Zs[]-2)
      P[] = {Xs[i],0,Zs[k], Xs[i+1],0,Zs[k], Xs[i+1],0,Zs[k+1], Xs[i],0,Zs[k+1]};
      Call Quad;
    EndIf
  EndFor
EndFor
// base cross member (y = 0): x in [-c, c], z in [-a, a], cut at x = 0, z = +-zd
Xc[] = {-c, 0, c};
Zc[] = {-a, -zd, zd, a};
For i In {0:1}
  For k In {0:2}
    P[] = {Xc[i],0,Zc[k], Xc[i+1],0,Zc[k], Xc[i+1],0,Zc[k+1], Xc[i],0,Zc[k+1]};
    Call Quad;
  EndFor
EndFor
// rear flanges: 45 deg folded strips on the rear vertical edges, y in [y1, ys]
For k In {0:1}
  zw = (k == 0) ? zl : zr;
  dz = (k == 0) ? gd : -gd;
  For j In {1:#Ys[]-3}
    P[] = {xb,Ys[j],zw, xb+gd,Ys[j],zw+dz, xb+gd,Ys[j+1],zw+dz, xb,Ys[j+1],zw};
    Call Quad;
  EndFor
EndFor

// ---------------------------------------------------------------- door
// O-grid: 4 patches between the square [-a,a]^2 (around (yc, 0)) and the
// circle of radius rd, split at 45 deg; arcs extruded by -td for the ring.
pc = newp; Point(pc) = {xf, yc, 0};
For q In {0:3}
  t0 = Pi/4 + q*Pi/2;
  t1 = t0 + Pi/2;
  // in the (z, y) plane: z = cos t, y = sin t
  pa = newp; Point(pa) = {xf, yc + rd*Sin(t0), rd*Cos(t0)};
  pb = newp; Point(pb) = {xf, yc + rd*Sin(t1), rd*Cos(t1)};
  sa = newp; Point(sa) = {xf, yc + a*Sqrt(2)*Sin(t0), a*Sqrt(2)*Cos(t0)};
  sb = newp; Point(sb) = {xf, yc + a*Sqrt(2)*Sin(t1), a*Sqrt(2)*Cos(t1)};
  arc[q] = newc; Circle(arc[q]) = {pa, pc, pb};
  l1 = newc; Line(l1) = {pb, sb};
  l2 = newc; Line(l2) = {sb, sa};
  l3 = newc; Line(l3) = {sa, pa};
  cl = newcl; Curve Loop(cl) = {arc[q], l1, l2, l3};
  s = news; Plane Surface(s) = {cl};
EndFor
For q In {0:3}
  Extrude {-td, 0, 0} { Curve{arc[q]}; }
EndFor
Recursive Delete { Point{pc}; }

// ---------------------------------------------------------------- glue
BooleanFragments{ Surface{:}; Delete; }{}

// ---------------------------------------------------------------- mesh
// Every curve gets n = max(1, round(L/h)) elements; L = chord for straight
// lines.  The door arcs (the only curved edges) get the count of the square
// side, as the O-grid patches need equal counts on opposite sides.
nsq = Round(2*a/h);
If (nsq < 2)
  nsq = 2;
EndIf
allc[] = Curve{:};
For ic In {0:#allc[]-1}
  cc = allc[ic];
  pp[] = PointsOf{ Curve{cc}; };
  p0[] = Point{pp[0]};
  p1[] = Point{pp[1]};
  ch = Sqrt((p1[0]-p0[0])^2 + (p1[1]-p0[1])^2 + (p1[2]-p0[2])^2);
  bb[] = BoundingBox Curve{cc};
  dg = Sqrt((bb[3]-bb[0])^2 + (bb[4]-bb[1])^2 + (bb[5]-bb[2])^2);
  If (Fabs(dg - ch) > 1e-6)
    Transfinite Curve{cc} = nsq + 1;
  Else
    n = Round(ch/h);
    If (n < 1)
      n = 1;
    EndIf
    Transfinite Curve{cc} = n + 1;
  EndIf
EndFor
Transfinite Surface{:};
Recombine Surface{:};

// ---------------------------------------------------------------- groups
e = 1e-5;
s_front[] = Surface In BoundingBox{xf-e, -e, zl-e, xf+e, H+e, zr+e};
s_back[]  = Surface In BoundingBox{xb-e, -e, zl-e, xb+e, H+e, zr+e};
s_left[]  = Surface In BoundingBox{xb-e, -e, zl-e, xf+e, H+e, zl+e};
s_right[] = Surface In BoundingBox{xb-e, -e, zr-e, xf+e, H+e, zr+e};
s_top[]   = Surface In BoundingBox{xb-e, H-e, zl-e, xf+e, H+e, zr+e};
s_cross[] = Surface In BoundingBox{-c-e, -e, -a-e, c+e, e, a+e};
s_base[]  = Surface In BoundingBox{xb-e, -e, zl-e, xf+e, e, zr+e};
s_base[] -= s_cross[];
s_ring[]  = Surface In BoundingBox{xf-td-e, yc-rd-e, -rd-e, xf+e, yc+rd+e, rd+e};
s_rf[]    = Surface In BoundingBox{xb-e, -e, zl-e, xb+gd+e, H+e, zl+gd+e};
s_rf[]   += Surface In BoundingBox{xb-e, -e, zr-gd-e, xb+gd+e, H+e, zr+e};

Physical Surface("front", 1)       = {s_front[]};
Physical Surface("back", 2)        = {s_back[]};
Physical Surface("left", 3)        = {s_left[]};
Physical Surface("right", 4)       = {s_right[]};
Physical Surface("top", 5)         = {s_top[]};
Physical Surface("base_frame", 6)  = {s_base[]};
Physical Surface("base_cross", 7)  = {s_cross[]};
Physical Surface("door_ring", 8)   = {s_ring[]};
Physical Surface("rear_flange", 9) = {s_rf[]};

c_bot[]  = Curve In BoundingBox{xb-e, -e, zl-e, xf+e, e, zl+e};
c_bot[] += Curve In BoundingBox{xb-e, -e, zr-e, xf+e, e, zr+e};
c_bot[] += Curve In BoundingBox{xb-e, -e, zl-e, xb+e, e, zr+e};
c_bot[] += Curve In BoundingBox{xf-e, -e, zl-e, xf+e, e, zr+e};
Physical Curve("bottom_edge", 11) = {c_bot[]};

p_feet[]  = Point In BoundingBox{xb-e, -e, zl-e, xb+e, e, zl+e};
p_feet[] += Point In BoundingBox{xb-e, -e, zr-e, xb+e, e, zr+e};
p_feet[] += Point In BoundingBox{xf-e, -e, zl-e, xf+e, e, zl+e};
p_feet[] += Point In BoundingBox{xf-e, -e, zr-e, xf+e, e, zr+e};
Physical Point("feet", 21) = {p_feet[]};
Physical Point("spring_top_left", 22)     = Point In BoundingBox{-e, ys-e, zl-e, e, ys+e, zl+e};
Physical Point("spring_top_right", 23)    = Point In BoundingBox{-e, ys-e, zr-e, e, ys+e, zr+e};
Physical Point("damper_bottom_left", 24)  = Point In BoundingBox{-e, -e, -zd-e, e, e, -zd+e};
Physical Point("damper_bottom_right", 25) = Point In BoundingBox{-e, -e, zd-e, e, e, zd+e};
